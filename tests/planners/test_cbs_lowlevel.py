"""CBS's low level and caches: memoised MDDs, batched constraints, soft sync, incremental h.

Every cache must give what a fresh computation gives: a memoised MDD equals one built from
scratch (and the dict-based :func:`build_mdd` on the same constraints), the compiled
constraint pass leaves the table as the per-constraint methods do, the incremental soft sync
holds exactly the given paths, and a node's incremental heuristic equals the one computed
with no inherited edge weights.
"""

import numpy as np
import pytest

from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import random_instance
from mapf_gym.planners.cbs import _PairWeights
from mapf_gym.planners.cbs_core import CBSSearch
from mapf_gym.planners.cbs_lowlevel import LowLevel, MDDMemo
from mapf_gym.planners.cbs_reasoning import EDGE, FINISH_AFTER, FINISH_BY, VERTEX, VERTEX_FROM
from mapf_gym.planners.mdd import build_mdd
from mapf_gym.planners.search import GridSolver

ROWS = [".....", ".@.@.", ".....", ".@...", "....."]


def _low(seed, rotation=False, k=0, robots=4):
    grid = GridMap.from_ascii("\n".join(ROWS))
    inst = random_instance(grid, robots, np.random.default_rng(seed), random_headings=rotation)
    solver = GridSolver(inst, k=k, headings=4 if rotation else 1)
    return grid, solver, LowLevel(solver, k)


def _random_cons(rng, grid, n):
    free = np.flatnonzero(grid.free.ravel())
    nbr = grid.neighbour_array()
    cons = []
    for _ in range(n):
        kind = int(rng.integers(4))
        cell = int(rng.choice(free))
        t = int(rng.integers(0, 8))
        if kind == VERTEX:
            cons.append((VERTEX, cell, t, t + int(rng.integers(0, 3))))
        elif kind == EDGE:
            cons.append((EDGE, cell, int(rng.choice([v for v in nbr[cell] if v >= 0])), t))
        elif kind == VERTEX_FROM:
            cons.append((VERTEX_FROM, cell, t + 4, 0))
        else:
            cons.append((FINISH_AFTER, t, 0, 0))
    return tuple(cons)


def _reference_mdd(low, agent, cons, cost):
    """The MDD from the dict-based :func:`build_mdd` (constraints sorted by kind)."""
    vertex, edge, forbid = {}, {}, {}
    for kind, a, b, c in cons:
        if kind == VERTEX:
            for t in range(b, c + 1):
                vertex.setdefault(t, set()).add(a)
        elif kind == EDGE:
            edge.setdefault(c, set()).add((a, b))
        elif kind == VERTEX_FROM:
            forbid[a] = min(b, forbid.get(a, b))
        elif cost <= a:
            return None
    goal = low.solver.goal_cell(agent)
    h = low.solver.distances.get(goal)
    start = low.solver.start_state(agent)
    return build_mdd(low.succ, low.cell_of, h, start, cost, goal, vertex, edge, forbid)


def _same(m1, m2):
    if m1 is None or m2 is None:
        return m1 is None and m2 is None
    return np.array_equal(m1.flat, m2.flat) and np.array_equal(m1.offsets, m2.offsets)


@pytest.mark.parametrize("rotation", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_memoised_mdd_equals_fresh_and_reference(rotation, seed):
    grid, solver, low = _low(seed, rotation)
    rng = np.random.default_rng(seed)
    some = 0
    for trial in range(12):
        agent = trial % 4
        cons = _random_cons(rng, grid, int(rng.integers(0, 5)))
        base = int(solver.shortest_cost(agent))
        for cost in range(base, base + 4):
            memo = low.mdd(agent, cons, cost)
            assert low.mdd(agent, cons, cost) is memo  # second call: from the memo
            assert _same(memo, low.build_mdd(agent, cons, cost))
            assert _same(memo, _reference_mdd(low, agent, cons, cost))
            some += memo is not None
    assert some > 10 and low.memo.hits >= 12 * 4


def test_memo_drops_oldest_beyond_its_size():
    memo = MDDMemo(size=2)
    for key in ("a", "b", "c"):
        memo.put((key,), None)
    assert memo.get(("a",)) == (False, None)
    assert memo.get(("c",)) == (True, None) and memo.hits == 1


@pytest.mark.parametrize("seed", range(3))
def test_batched_constraints_match_table_methods(seed):
    grid, solver, low = _low(seed)
    rng = np.random.default_rng(seed)
    cons = _random_cons(rng, grid, 8)
    ref = solver.new_table()
    for kind, a, b, c in cons:
        if kind == VERTEX:
            ref.add_vertex(a, b, c)
        elif kind == EDGE:
            ref.add_edge(a, b, c)
        elif kind == VERTEX_FROM:
            ref.add_vertex_from(a, b)
        else:
            ref.add_finish_after(a)
    low._apply(cons, 1)
    t = low.table
    n = min(len(t.hard.occ), len(ref.hard.occ))
    assert np.array_equal(t.hard.occ[:n], ref.hard.occ[:n]) and not t.hard.occ[n:].any()
    assert np.array_equal(t.hard.edge[:n], ref.hard.edge[:n])
    assert np.array_equal(t.hard.park_from, ref.hard.park_from)
    assert t.finish_after == ref.finish_after and t.static_time() == ref.static_time()
    for cell in range(t.num_cells):
        assert t.goal_last(cell) == ref.goal_last(cell)
    low._apply(cons, -1)
    assert not t.hard.occ.any() and not t.hard.edge.any() and t.finish_after == -1


def test_soft_sync_holds_exactly_the_given_paths():
    _, solver, low = _low(0)
    paths = [low.plan(i, (), None)[0] for i in range(4)]
    other = low.plan(1, ((VERTEX, int(paths[1].cells[1]), 1, 1),), None)[0]
    for agents, ps, skip in [
        (range(4), paths, 2),
        (range(4), [paths[0], other, paths[2], paths[3]], 0),
        (range(2), paths[:2], -1),
    ]:
        low.sync_soft(agents, ps, skip)
        ref = solver.new_table()
        for a, p in zip(agents, ps):
            if a != skip:
                ref.soft_reserve(p)
        n = min(len(ref.soft.occ), len(low.table.soft.occ))
        assert np.array_equal(low.table.soft.occ[:n], ref.soft.occ[:n])
        assert not low.table.soft.occ[n:].any()
        assert np.array_equal(low.table.soft.park_from, ref.soft.park_from)
    low.clear_soft()
    assert low.table.num_soft == 0 and not low.table.soft.occ.any()


@pytest.mark.parametrize("heuristic", ["cg", "dg", "wdg"])
@pytest.mark.parametrize("seed", range(3))
def test_incremental_heuristic_equals_fresh(heuristic, seed):
    _, solver, low = _low(10 + seed, robots=6)
    pairs = _PairWeights(low, 64, None, {})
    search = CBSSearch(low, range(6), heuristic, pair_weight=pairs)
    pairs.agents = search.agents
    search.root([low.plan(i, (), None)[0] for i in range(6)])
    checked = 0
    for _ in range(30):
        if not search.open or not search.open[0][3].conflicts:
            break
        search.run(None, node_limit=search.expanded + 1)
        for *_, node in search.open:
            if node.edges and node.conflicts:
                h = search.compute_h(node)
                inherited = dict(node.edges)
                node.edges, node.types, node.mdds = {}, {}, {}
                assert search.compute_h(node) == h
                assert node.edges == inherited
                checked += 1
    assert checked > 0


@pytest.mark.parametrize("rotation", [False, True])
def test_finish_by_bounds_paths_and_mdds(rotation):
    _, solver, low = _low(3, rotation)
    best, _ = low.plan(0, (), None)
    cost = best.arrival
    path, status = low.plan(0, ((FINISH_BY, cost - 1, 0, 0),), None)
    assert path is None and status == "infeasible"  # no path finishes that early
    delay = ((VERTEX, int(best.cells[min(1, cost)]), 1, 1), (FINISH_BY, cost, 0, 0))
    path, status = low.plan(0, delay, None)  # a forced detour that would finish late
    assert path is None or path.arrival <= cost
    bounded, free = low.mdd(0, ((FINISH_BY, cost, 0, 0),), cost), low.mdd(0, (), cost)
    assert np.array_equal(bounded.flat, free.flat)
    assert low.mdd(0, ((FINISH_BY, cost, 0, 0),), cost + 1) is None
