"""The low level's cost bound (``max_cost``), which LNS repairs use to stop early."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.maps import GridMap, random_instance
from mapf_gym.planners import RotationModel, StandardModel

GRID = GridMap.from_ascii(
    """
    ........
    .@@.@.@.
    ........
    .@.@..@.
    ........
    """
)


@pytest.mark.parametrize("model", [StandardModel(0), StandardModel(1), RotationModel(0)])
def test_bound_keeps_optimal_cost_and_prunes_below_it(model):
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(15):
        inst = random_instance(GRID, 6, rng)
        solver = model.solver(inst)
        table = solver.new_table()
        for agent in range(inst.num_robots):
            free = solver.plan(agent, table)
            if free.path is None:
                break
            cost = free.path.arrival
            tight = solver.plan(agent, table, max_cost=cost)
            assert tight.status == "found" and tight.path.arrival == cost
            loose = solver.plan(agent, table, max_cost=cost + 5)
            assert loose.status == "found" and loose.path.arrival == cost
            under = solver.plan(agent, table, max_cost=cost - 1)
            assert under.status == "infeasible" and under.path is None
            checked += 1
            table.reserve(free.path)
    assert checked > 50


def test_bound_below_shortest_distance_expands_nothing():
    inst = random_instance(GRID, 2, np.random.default_rng(0))
    solver = StandardModel().solver(inst)
    low = int(solver.shortest_cost(0))
    out = solver.plan(0, solver.new_table(), max_cost=low - 1)
    assert out.status == "infeasible" and out.expanded == 0
