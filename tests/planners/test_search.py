"""The shared low level (numba space-time A*) and its constraint table."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.planners import RotationModel, StandardModel
from mapf_gym.planners.constraints import ConstraintTable, GridPath, ReservationSet

GRID = GridMap.from_ascii(
    """
    ......
    .@@.@.
    ......
    .@.@..
    """
)


def _cell(x, y, w=GRID.width):
    return y * w + x


def _brute_force_cost(inst, agent, table, horizon=40):
    """Earliest arrival by BFS over (cell, t) using the table's own queries (standard)."""
    grid = inst.grid
    w = grid.width
    start, goal = _cell(*inst.start(agent), w), _cell(*inst.goal(agent), w)
    last = table.goal_last(goal)
    starts = {_cell(*inst.start(j), w) for j in range(inst.num_robots) if j != agent}
    if table.blocked(start, 0):
        return None
    frontier, seen = deque([(start, 0)]), {(start, 0)}
    while frontier:
        c, t = frontier.popleft()
        if c == goal and t > last:
            return t
        if t >= horizon:
            continue
        x, y = c % w, c // w
        for nx, ny in [(x, y)] + grid.neighbours(x, y):
            c2 = ny * w + nx
            if table.blocked(c2, t + 1) or (c2 != c and table.edge_blocked(c, c2, t)):
                continue
            if t + 1 <= table.k and c2 in starts:
                continue
            if (c2, t + 1) not in seen:
                seen.add((c2, t + 1))
                frontier.append((c2, t + 1))
    return None


@pytest.mark.parametrize("k", [0, 1, 2])
def test_optimal_against_brute_force(k):
    rng = np.random.default_rng(10 + k)
    model = StandardModel(k)
    compared = 0
    for _ in range(40):
        inst = random_instance(GRID, 4, rng)
        solver = model.solver(inst)
        table = solver.new_table()
        for agent in range(inst.num_robots):
            out = solver.plan(agent, table)
            expect = _brute_force_cost(inst, agent, table)
            if expect is None:
                assert out.path is None
                break
            compared += 1
            assert out.status == "found" and out.path.cost == expect
            table.reserve(out.path)
    assert compared > 60


def test_shortest_path_matches_bfs_distance():
    rng = np.random.default_rng(3)
    for model in (StandardModel(), RotationModel()):
        inst = random_instance(GRID, 6, rng, random_headings=True)
        solver = model.solver(inst)
        table = solver.new_table()
        for i in range(inst.num_robots):
            out = solver.plan(i, table)
            assert out.path.cost == solver.shortest_cost(i)
            assert out.path.cells[0] == _cell(*inst.start(i))
            assert out.path.cells[-1] == _cell(*inst.goal(i))


def test_rotation_costs_turns():
    inst = Instance(GridMap.from_ascii("...."), [[0, 0]], [[3, 0]], start_headings=[3])
    solver = RotationModel().solver(inst)
    out = solver.plan(0, solver.new_table())
    assert out.path.cost == 5  # two quarter turns to face east, then three moves
    assert (out.path.states % 4).tolist() == [3, 0, 1, 1, 1, 1] or (
        out.path.states % 4
    ).tolist() == [3, 2, 1, 1, 1, 1]


def test_goal_rule_waits_for_late_traffic():
    grid = GridMap.from_ascii("......")
    inst = Instance(grid, [[0, 0], [5, 0]], [[2, 0], [4, 0]])
    solver = StandardModel().solver(inst)
    table = solver.new_table()
    table.add_vertex(2, 7)  # someone is at the goal at time 7
    out = solver.plan(0, table)
    assert out.path.cost == 8 and out.path.cells[-1] == 2


def test_vertex_and_edge_constraints_and_removal():
    grid = GridMap.from_ascii("...")
    inst = Instance(grid, [[0, 0]], [[2, 0]])
    solver = StandardModel().solver(inst)
    table = solver.new_table()
    table.add_vertex(1, 1)
    assert solver.plan(0, table).path.cost == 3
    table.add_edge(0, 1, 1)
    assert solver.plan(0, table).path.cost == 4
    table.remove_edge(0, 1, 1)
    table.remove_vertex(1, 1)
    assert solver.plan(0, table).path.cost == 2
    table.add_vertex(1, 0, 50)  # range constraint
    assert solver.plan(0, table).path.cost == 52


def test_parked_robot_on_only_route_is_infeasible_fast():
    grid = GridMap.from_ascii("...")
    inst = Instance(grid, [[0, 0], [1, 0]], [[2, 0], [1, 0]])
    solver = StandardModel().solver(inst)
    table = solver.new_table()
    table.reserve(GridPath(np.array([1]), np.array([1])))
    out = solver.plan(0, table)
    assert out.status == "infeasible" and out.path is None


def test_budget_and_deadline_timeout():
    inst = random_instance(
        GridMap.from_ascii("\n".join(["." * 30] * 30)), 2, np.random.default_rng(0)
    )
    solver = StandardModel().solver(inst)
    table = solver.new_table()
    table.add_vertex(_cell(*inst.goal(0), 30), 400)
    assert solver.plan(0, table, max_expansions=10).status == "timeout"
    assert solver.plan(0, table, deadline=0.0).status == "timeout"
    assert solver.plan(0, table).status == "found"


def test_k_robust_reservation_window_and_release():
    table = ConstraintTable(GRID, k=2)
    path = GridPath(np.array([0, 1, 2]), np.array([0, 1, 2]))
    table.reserve(path)
    assert [table.blocked(1, t) for t in range(6)] == [True, True, True, True, False, False]
    assert table.blocked(2, 10**6) and table.blocked(2, 0) and not table.blocked(3, 0)
    table.release(path)
    assert not any(table.blocked(c, t) for c in range(4) for t in range(8))
    with pytest.raises(ValueError):
        table.release(path)


def test_soft_table_breaks_ties():
    grid = GridMap.from_ascii(
        """
        ...
        .@.
        ...
        """
    )
    inst = Instance(grid, [[0, 0], [0, 2]], [[2, 2], [2, 0]])
    solver = StandardModel().solver(inst)
    table = solver.new_table()
    via_top = GridPath(*(np.array([3, 0, 1, 2]),) * 2)  # (0,1)->(0,0)->(1,0)->(2,0)
    base = solver.plan(0, table).path
    table.soft_reserve(GridPath(base.cells, base.cells))
    other = solver.plan(0, table).path
    assert other.cost == base.cost and set(other.cells[1:-1]).isdisjoint(base.cells[1:-1])
    table.soft_release(GridPath(base.cells, base.cells))
    assert table.num_soft == 0 and via_top.cost == 3


def test_start_rule_keeps_others_off_starts():
    grid = GridMap.from_ascii(
        """
        ...
        @.@
        """
    )
    # robot 1 sits at (1,1); robot 0 goes (0,0)->(2,0) and never needs (1,1)
    inst = Instance(grid, [[0, 0], [1, 1]], [[2, 0], [1, 0]])
    solver = StandardModel(k=1).solver(inst)
    out = solver.plan(1, solver.new_table())
    assert out.path.cost == 1


def test_reservation_set_sync_variants():
    table = ConstraintTable(GRID)
    rs = ReservationSet(table)
    p = [GridPath(np.array([c]), np.array([c])) for c in (0, 5, 6)]
    rs.sync_masked(p, np.array([True, False, True]))
    assert table.blocked(0, 3) and not table.blocked(5, 3) and table.blocked(6, 3)
    q = list(p)
    q[0] = GridPath(np.array([12]), np.array([12]))
    rs.sync_masked(q, np.array([True, True, False]))
    assert not table.blocked(0, 3) and table.blocked(12, 3) and table.blocked(5, 3)
    rs.sync({})
    assert not any(table.blocked(c, 3) for c in (0, 5, 6, 12))
