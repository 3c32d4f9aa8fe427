"""The SIPP grid low level: same optimal costs as the space-time A*, valid paths, limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get
from mapf_gym.planners.grid_sipp import choose_low_level
from mapf_gym.planners.search import GridSolver

GRID = GridMap.from_ascii(
    """
    .......
    .@@.@..
    .......
    .@.@@..
    ...@...
    """
)


def _check_path(solver, table, agent, path):
    """Independent check of one path against the table, the model's moves and the goal rule."""
    cells, states, nbr = path.cells, path.states, solver.nbr
    assert states[0] == solver.start_state(agent) and cells[-1] == solver.goal_cell(agent)
    others = {solver.start_state(j) // solver.headings for j in range(solver.instance.num_robots)}
    others.discard(solver.start_state(agent) // solver.headings)
    for t in range(len(cells)):
        assert not table.blocked(int(cells[t]), t)
        assert not (t <= solver.k and t > 0 and int(cells[t]) in others)
        if t == 0:
            continue
        a, b = int(states[t - 1]), int(states[t])
        if solver.headings == 1:
            assert b == a or b in nbr[a]
        else:
            turn = a // 4 == b // 4 and (a - b) % 2 == 1
            assert a == b or turn or (a % 4 == b % 4 and nbr[a // 4, a % 4] == b // 4)
        if cells[t] != cells[t - 1]:
            assert not table.edge_blocked(int(cells[t - 1]), int(cells[t]), t - 1)
    assert table.goal_last(int(cells[-1])) < path.arrival


_CONSTRAINT = st.tuples(
    st.sampled_from(["vertex", "range", "edge", "from", "finish"]),
    st.integers(0, GRID.width * GRID.height - 1),
    st.integers(0, 14),
    st.integers(0, 5),
    st.integers(0, 3),
)


def _apply(tables, solver, kind, cell, t, span, d):
    """Add one random constraint to every table (skipped when it does not apply)."""
    if not GRID.is_free(cell % GRID.width, cell // GRID.width):
        return
    for table in tables:
        if kind == "vertex":
            table.add_vertex(cell, t)
        elif kind == "range":
            table.add_vertex(cell, t, t + 3 * span)
        elif kind == "edge" and solver.nbr[cell, d] >= 0:
            table.add_edge(cell, int(solver.nbr[cell, d]), t)
        elif kind == "from":
            table.add_vertex_from(cell, t + 6)
        elif kind == "finish":
            table.add_finish_after(t)


@settings(max_examples=120, deadline=None)
@given(
    seed=st.integers(0, 10**6),
    headings=st.sampled_from([1, 4]),
    k=st.integers(0, 2),
    constraints=st.lists(_CONSTRAINT, max_size=16),
    reserve=st.booleans(),
    soft=st.booleans(),
)
def test_sipp_cost_equals_space_time_astar(seed, headings, k, constraints, reserve, soft):
    inst = random_instance(GRID, 3, np.random.default_rng(seed), random_headings=True)
    astar = GridSolver(inst, k=k, headings=headings, low_level="astar")
    sipp = GridSolver(inst, k=k, headings=headings, low_level="sipp")
    tables = [astar.new_table(), sipp.new_table()]
    for con in constraints:
        _apply(tables, astar, *con)
    for other, on in ((1, reserve), (2, soft)):
        path = astar.plan(other, astar.new_table()).path if on else None
        for table in tables if path is not None else ():
            (table.reserve if other == 1 else table.soft_reserve)(path)
    want, got = astar.plan(0, tables[0]), sipp.plan(0, tables[1])
    assert got.status == want.status and astar.sipp_calls == 0
    if want.path is not None:
        assert got.path.cost == want.path.cost
        _check_path(sipp, tables[1], 0, got.path)


@pytest.mark.parametrize("headings", [1, 4])
def test_long_wait_is_one_interval(headings):
    grid = GridMap.from_ascii("\n".join(["......@@@"] * 5 + ["........."]))
    inst = Instance(grid, [[0, 0]], [[8, 5]])
    outs = {}
    for low_level in ("astar", "sipp"):
        solver = GridSolver(inst, headings=headings, low_level=low_level)
        table = solver.new_table()
        table.add_vertex(5 * 9 + 6, 0, 300)  # the corridor's first cell is busy until 300
        outs[low_level] = solver.plan(0, table)
        _check_path(solver, table, 0, outs[low_level].path)
    assert outs["sipp"].path.cost == outs["astar"].path.cost == 303
    assert outs["sipp"].expanded * 20 < outs["astar"].expanded


def test_sipp_limits_and_bounds():
    grid = GridMap.from_ascii("\n".join(["." * 30] * 30))
    inst = random_instance(grid, 2, np.random.default_rng(0))
    solver = GridSolver(inst, low_level="sipp")
    table = solver.new_table()
    table.add_vertex(solver.goal_cell(0), 400)
    cost = int(solver.plan(0, table).path.cost)
    assert solver.plan(0, table, max_expansions=3).status == "timeout"
    assert solver.plan(0, table, deadline=0.0).status == "timeout"
    assert solver.plan(0, table, max_cost=cost - 1).status == "infeasible"
    assert solver.plan(0, table, max_cost=cost).path.cost == cost
    table.add_vertex(solver.start_state(0), 0)
    assert solver.plan(0, table).status == "infeasible"


def test_low_level_option_and_auto_choice():
    inst = random_instance(GRID, 2, np.random.default_rng(1))
    solver = GridSolver(inst)
    table = solver.new_table()
    path = solver.plan(1, table).path
    assert choose_low_level("auto", table, 4, 2) == "astar"  # no hard entry: the A*
    table.add_vertex(3, 2, 4)  # standard model, k = 0, constraints only (CBS): the A*
    assert choose_low_level("auto", table, 1, 0) == "astar"
    assert choose_low_level("astar", table, 4, 1) == "astar"
    assert choose_low_level("auto", table, 4, 0) == choose_low_level("auto", table, 1, 1) == "sipp"
    table.reserve(path)  # reserved paths (PP, PBS, LNS): SIPP
    assert choose_low_level("auto", table, 1, 0) == "sipp" == choose_low_level("sipp", table, 1, 0)
    solver.plan(0, table)
    assert solver.sipp_calls == 1
    table.release(path)
    assert choose_low_level("auto", table, 1, 0) == "astar"
    with pytest.raises(ConfigError, match="low level"):
        get("cbs", low_level="dijkstra")
    with pytest.raises(ConfigError, match="grid model"):
        inst = random_instance(GRID, 2, np.random.default_rng(1))
        get("pp", low_level="sipp").solve(inst, model="kinodynamic", time_limit=5)


@pytest.mark.parametrize(
    ("planner", "options"), [("pp-restarts", {"max_restarts": 20}), ("pbs", {}), ("cbs", {})]
)
@pytest.mark.parametrize(("model", "k"), [("standard", 1), ("rotation", 0)])
def test_planners_run_on_sipp(planner, options, model, k):
    inst = random_instance(GRID, 5, np.random.default_rng(4), random_headings=True)
    res = {}
    for low_level in ("astar", "sipp"):
        res[low_level] = get(planner, low_level=low_level, **options).solve(
            inst, model=model, k=k, time_limit=20
        )
        assert res[low_level].solved and validate(res[low_level].plan, inst, k=k).valid
    stats = res["sipp"].stats
    assert stats["sipp_calls"] == stats["low_level_calls"] > 0
    assert res["astar"].stats["sipp_calls"] == 0
    if planner == "cbs":  # optimal: the same sum of costs
        assert res["sipp"].soc == res["astar"].soc
