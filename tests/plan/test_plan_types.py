"""Tests of mapf_gym.plan.types: RobotPath and Plan."""

import numpy as np
import pytest

from mapf_gym.errors import PlanFormatError
from mapf_gym.plan import MODELS, Plan, RobotPath


def test_from_cells_one_waypoint_per_timestep():
    p = RobotPath.from_cells([(0, 0), (1, 0), (1, 1)])
    assert p.cells.tolist() == [[0, 0], [1, 0], [1, 1]]
    assert p.times.tolist() == [0.0, 1.0, 2.0]
    assert p.headings is None
    assert len(p) == 3 and p.start == (0, 0) and p.end == (1, 1) and p.end_time == 2.0
    assert RobotPath.from_cells([(3, 4)], start_time=5).times.tolist() == [5.0]


def test_arrays_are_read_only_copies():
    cells = np.array([[0, 0], [1, 0]])
    p = RobotPath(cells, [0, 1], [1, 1])
    cells[0, 0] = 9
    assert p.cells[0, 0] == 0
    for arr in (p.cells, p.times, p.headings):
        with pytest.raises(ValueError):
            arr[0] = 1
    assert p.cells.dtype == np.int64 and p.times.dtype == np.float64


@pytest.mark.parametrize(
    "cells, times, headings, match",
    [
        ([], [], None, "shape"),
        ([1, 2, 3], [0], None, "shape"),
        ([[0, 0, 0]], [0], None, "shape"),
        ([[0, 0], [1, 0]], [0], None, "2 cells but 1 times"),
        ([[0, 0], [1, 0]], [0, 1], [1], "2 cells but 1 headings"),
        ([[0, 0]], [0], [4], "0..3"),
        ([[0, 0]], [0], [-1], "0..3"),
    ],
)
def test_robot_path_rejects_bad_shapes(cells, times, headings, match):
    with pytest.raises(PlanFormatError, match=match):
        RobotPath(cells, times, headings)


@pytest.mark.parametrize(
    "cells, cost",
    [
        ([(2, 2)], 0.0),  # never moves
        ([(2, 2), (2, 2), (2, 2)], 0.0),  # waits on its goal
        ([(0, 0), (1, 0)], 1.0),
        ([(0, 0), (1, 0), (1, 0), (1, 0)], 1.0),  # waits at the goal after arriving: free
        ([(0, 0), (0, 0), (1, 0)], 2.0),  # waits before arriving: counted
        ([(1, 0), (2, 0), (1, 0), (1, 0)], 2.0),  # leaves its goal and comes back
        ([(1, 0), (1, 0), (2, 0), (2, 0), (1, 0), (1, 0)], 4.0),
    ],
)
def test_cost_rules(cells, cost):
    assert RobotPath.from_cells(cells).cost() == cost


def test_cost_uses_times_not_indices():
    # a wait written as a jump in time (timed files leave out repeated timesteps)
    p = RobotPath([(0, 0), (0, 0), (1, 0), (1, 0)], [0, 5, 6, 9])
    assert p.cost() == 6.0
    # continuous times
    assert RobotPath([(0, 0), (1, 0), (2, 0)], [0.0, 2.25, 3.5]).cost() == 3.5


def test_cell_at_and_num_moves():
    p = RobotPath([(0, 0), (0, 0), (1, 0), (1, 1)], [0, 2, 3, 4])
    assert p.cell_at(-1) == (0, 0)
    assert p.cell_at(0) == (0, 0) and p.cell_at(2.5) == (0, 0)
    assert p.cell_at(3) == (1, 0) and p.cell_at(3.99) == (1, 0)
    assert p.cell_at(4) == (1, 1) and p.cell_at(100) == (1, 1)
    assert p.num_moves() == 2


def test_to_dict():
    assert RobotPath.from_cells([(0, 0), (1, 0)]).to_dict() == {
        "cells": [[0, 0], [1, 0]],
        "times": [0.0, 1.0],
    }
    d = RobotPath([(0, 0), (0, 0)], [0, 1], [0, 1]).to_dict()
    assert d["headings"] == [0, 1]


def test_plan_costs_soc_makespan():
    plan = Plan.from_cell_paths(
        [
            [(0, 0), (1, 0), (2, 0), (2, 0)],  # 2
            [(3, 3)],  # 0
            [(1, 1), (1, 2), (1, 1), (1, 1)],  # leaves and returns: 2
            [(4, 0), (4, 0), (4, 1)],  # 2
        ]
    )
    assert plan.costs().tolist() == [2.0, 0.0, 2.0, 2.0]
    assert plan.soc == 6.0 and plan.makespan == 2.0
    assert plan.num_robots == len(plan) == 4
    assert plan[1].start == (3, 3)
    assert [p.start for p in plan] == [(0, 0), (3, 3), (1, 1), (4, 0)]
    assert plan.model == "standard" and not plan.continuous and plan.time_unit == "step"
    assert not plan.has_headings


def test_plan_models_and_flags():
    assert set(MODELS) == {"standard", "rotation", "kinodynamic", "unknown"}
    kino = Plan((RobotPath([(0, 0), (1, 0)], [0, 1.5]),), model="kinodynamic")
    assert kino.continuous and kino.time_unit == "s" and kino.soc == 1.5
    rot = Plan((RobotPath([(0, 0), (0, 0)], [0, 1], [0, 1]),), model="rotation")
    assert rot.has_headings and not rot.continuous
    mixed = Plan((rot[0], RobotPath.from_cells([(1, 1)])), model="rotation")
    assert not mixed.has_headings
    with pytest.raises(PlanFormatError, match="unknown plan model"):
        Plan((), model="teleport")


def test_empty_plan():
    plan = Plan(())
    assert plan.num_robots == 0 and plan.soc == 0.0 and plan.makespan == 0.0
    assert not plan.has_headings
    assert isinstance(Plan([RobotPath.from_cells([(0, 0)])]).paths, tuple)
