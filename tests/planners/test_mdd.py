import itertools

import numpy as np
import pytest

from mapf_gym.maps.grid import GridMap
from mapf_gym.planners.heuristics import DistanceCache
from mapf_gym.planners.mdd import (
    build_mdd,
    is_cardinal_edge,
    is_cardinal_vertex,
    state_graph,
)
from mapf_gym.planners.mdd_joint import dependent


def _graph(rows, rotation):
    grid = GridMap.from_ascii("\n".join(rows))
    cache = DistanceCache(grid, headings=4 if rotation else 1)
    succ, cell_of = state_graph(cache.nbr, rotation)
    return grid, cache, succ, cell_of


def _all_paths(succ, cell_of, start, cost, goal, vertex, edge):
    """Every state sequence of ``cost`` steps ending at the goal cell, obeying constraints."""
    out = []

    def rec(seq):
        t = len(seq) - 1
        if t == cost:
            if cell_of[seq[-1]] == goal:
                out.append(list(seq))
            return
        for s in succ[seq[-1]]:
            if s < 0:
                continue
            c, p = int(cell_of[s]), int(cell_of[seq[-1]])
            if c in vertex.get(t + 1, ()) or (p, c) in edge.get(t, ()):
                continue
            rec(seq + [int(s)])

    if int(cell_of[start]) not in vertex.get(0, ()):
        rec([start])
    blocked_after = any(t >= cost and goal in cs for t, cs in vertex.items())
    return [] if blocked_after else out


ROWS = ["....", ".@..", "..@.", "...."]


@pytest.mark.parametrize("rotation", [False, True])
@pytest.mark.parametrize("seed", range(6))
def test_mdd_matches_brute_force(rotation, seed):
    rng = np.random.default_rng(seed)
    grid, cache, succ, cell_of = _graph(["...", ".@.", "..."] if rotation else ROWS, rotation)
    free = np.flatnonzero(grid.free.ravel())
    s_cell, goal = (int(c) for c in rng.choice(free, 2, replace=False))
    start = s_cell * 4 + int(rng.integers(4)) if rotation else s_cell
    h = cache.get(goal).astype(np.int64)
    vertex, edge = {}, {}
    for _ in range(3):
        vertex.setdefault(int(rng.integers(1, 6)), set()).add(int(rng.choice(free)))
    a = int(rng.choice(free))
    nb = [int(x) for x in cache.nbr[a] if x >= 0]
    edge.setdefault(int(rng.integers(0, 5)), set()).add((a, nb[0]))
    for cost in range(int(h[start]), int(h[start]) + 3):
        paths = _all_paths(succ, cell_of, start, cost, goal, vertex, edge)
        mdd = build_mdd(succ, cell_of, h, start, cost, goal, vertex, edge)
        if not paths:
            assert mdd is None
            continue
        assert mdd is not None and mdd.cost == cost
        for t in range(cost + 1):
            assert sorted({p[t] for p in paths}) == mdd.levels[t].tolist()
            cells = sorted({int(cell_of[p[t]]) for p in paths})
            assert cells == mdd.cells[t].tolist()
            only = cells[0] if len(cells) == 1 else -1
            assert mdd.only_cell(t) == only
            for c in cells:  # cardinal iff every path visits c at t
                assert is_cardinal_vertex(mdd, c, t) == all(cell_of[p[t]] == c for p in paths)
        for t in range(cost):
            moves = {(int(cell_of[p[t]]), int(cell_of[p[t + 1]])) for p in paths}
            for u, v in moves:
                if u != v:
                    assert is_cardinal_edge(mdd, u, v, t) == (moves == {(u, v)})
        assert is_cardinal_vertex(mdd, goal, cost + 2)  # parked at its goal


def test_forbid_from_and_goal_rule():
    grid, cache, succ, cell_of = _graph(["...."], False)
    h = cache.get(3).astype(np.int64)
    assert build_mdd(succ, cell_of, h, 0, 3, 3, vertex={5: {3}}) is None
    mdd = build_mdd(succ, cell_of, h, 0, 6, 3, vertex={5: {3}})
    assert mdd is not None and mdd.levels[5].tolist() == [2]
    assert build_mdd(succ, cell_of, h, 0, 5, 3, forbid_from={1: 1}) is None
    mdd = build_mdd(succ, cell_of, h, 0, 4, 3, forbid_from={2: 3})
    assert mdd is not None and mdd.cells[3].tolist() == [3]
    assert build_mdd(succ, cell_of, h, 0, 4, 3, forbid_from={3: 9}) is None


def _joint_brute(pa, pb, cell_of, k=0):
    """Whether no pair of paths is free of vertex, swap and (``k = 1``) one-step conflicts."""
    for a, b in itertools.product(pa, pb):
        n = max(len(a), len(b)) + 1
        a = a + [a[-1]] * (n - len(a))
        b = b + [b[-1]] * (n - len(b))
        ok = True
        for t in range(n):
            ca, cb = cell_of[a[t]], cell_of[b[t]]
            if ca == cb or (t and ca == cell_of[b[t - 1]] and cb == cell_of[a[t - 1]]):
                ok = False
                break
            if k and t and (ca == cell_of[b[t - 1]] or cb == cell_of[a[t - 1]]):
                ok = False
                break
        if ok:
            return False
    return True


@pytest.mark.parametrize("k", [0, 1])
@pytest.mark.parametrize("rotation", [False, True])
@pytest.mark.parametrize("seed", range(8))
def test_dependent_matches_brute_force(rotation, seed, k):
    rng = np.random.default_rng(100 + seed)
    rows = ["...", ".@.", "..."] if seed % 2 else ["....", "@.@."]
    grid, cache, succ, cell_of = _graph(rows, rotation)
    free = np.flatnonzero(grid.free.ravel())
    cells = [int(c) for c in rng.choice(free, 4, replace=False)]
    mdds, paths = [], []
    for s_cell, goal in ((cells[0], cells[1]), (cells[2], cells[3])):
        start = s_cell * 4 + int(rng.integers(4)) if rotation else s_cell
        h = cache.get(goal).astype(np.int64)
        cost = int(h[start]) + int(rng.integers(2))
        mdds.append(build_mdd(succ, cell_of, h, start, cost, goal))
        paths.append(_all_paths(succ, cell_of, start, cost, goal, {}, {}))
    assert dependent(mdds[0], mdds[1], succ, cell_of, k) == _joint_brute(*paths, cell_of, k)


def test_dependent_rejects_k_above_one():
    _, cache, succ, cell_of = _graph(["...."], False)
    mdd = build_mdd(succ, cell_of, cache.get(3).astype(np.int64), 0, 3, 3)
    with pytest.raises(ValueError):
        dependent(mdd, mdd, succ, cell_of, 2)
