"""CBS: optimal against an independent joint-space Dijkstra, valid, and clean timeouts."""

import heapq
import itertools
import time

import numpy as np
import pytest

from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance, random_instance
from mapf_gym.maps.movingai import load_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get
from mapf_gym.planners.cbs_core import split
from mapf_gym.planners.conflicts import Conflict

MAPS = [
    ["...", ".@.", "..."],
    ["....", ".@@.", "...."],
    ["..@.", "....", ".@..", "...."],
    ["...", "...", "..."],
]


def _succ(grid, rotation):
    """Successor function of one robot: state -> list of states (cells or (cell, heading))."""
    steps = [(0, -1), (1, 0), (0, 1), (-1, 0)]

    def std(s):
        x, y = s
        out = [s]
        for dx, dy in steps:
            if grid.is_free(x + dx, y + dy):
                out.append((x + dx, y + dy))
        return out

    def rot(s):
        x, y, h = s
        out = [s, (x, y, (h + 1) % 4), (x, y, (h + 3) % 4)]
        dx, dy = steps[h]
        if grid.is_free(x + dx, y + dy):
            out.append((x + dx, y + dy, h))
        return out

    return rot if rotation else std


def optimal_soc(inst, rotation=False, k=0):
    """Least sum of costs by Dijkstra over joint states (k <= 1), or None if unsolvable.

    A robot pays 1 per timestep until it commits to stay at its goal for ever; committed
    robots keep blocking their goal. Conflicts: same cell, swaps, and for k = 1 entering a
    cell another robot occupied one step before.
    """
    assert k in (0, 1)
    n = inst.num_robots
    succ = _succ(inst.grid, rotation)
    cell = (lambda s: s[:2]) if rotation else (lambda s: s)
    starts = tuple(
        (*inst.start(i), inst.start_heading(i)) if rotation else inst.start(i) for i in range(n)
    )
    goals = [inst.goal(i) for i in range(n)]

    def commits(pos, done):
        free = [i for i in range(n) if not done[i] and cell(pos[i]) == goals[i]]
        for r in range(len(free) + 1):
            for sub in itertools.combinations(free, r):
                d = list(done)
                for i in sub:
                    d[i] = True
                yield tuple(d)

    dist = {}
    heap = []
    for d in commits(starts, (False,) * n):
        dist[(starts, d)] = 0
        heapq.heappush(heap, (0, starts, d))
    while heap:
        c, pos, done = heapq.heappop(heap)
        if dist.get((pos, done)) != c:
            continue
        if all(done):
            return c
        options = [[pos[i]] if done[i] else succ(pos[i]) for i in range(n)]
        step = sum(not d for d in done)
        for new in itertools.product(*options):
            cells = [cell(s) for s in new]
            old = [cell(s) for s in pos]
            if len(set(cells)) < n:
                continue
            bad = False
            for i in range(n):
                for j in range(n):
                    if i == j:
                        continue
                    if cells[i] == old[j] and cells[j] == old[i] and cells[i] != old[i]:
                        bad = True
                    if k >= 1 and cells[i] == old[j]:
                        bad = True
            if bad:
                continue
            for d in commits(new, done):
                key = (new, d)
                if c + step < dist.get(key, 10**9):
                    dist[key] = c + step
                    heapq.heappush(heap, (c + step, new, d))
    return None


def _tiny(seed, robots, rotation=False, k=0):
    """A solvable random instance and its optimal sum of costs."""
    rng = np.random.default_rng(seed)
    grid = GridMap.from_ascii("\n".join(MAPS[seed % len(MAPS)]))
    while True:
        inst = random_instance(grid, robots, rng, random_headings=rotation)
        best = optimal_soc(inst, rotation, k)
        if best is not None:
            return inst, best


@pytest.mark.parametrize("seed", range(12))
def test_cbs_optimal_standard(seed):
    inst, best = _tiny(seed, 3 if seed % 4 == 2 else 2 + seed % 3)  # 4 robots on small maps
    res = get("cbs").solve(inst, time_limit=20)
    assert res.status == "solved"
    assert validate(res.plan, inst).valid
    assert res.soc == best
    assert res.stats["lower_bound"] == best


@pytest.mark.parametrize(
    "seed,robots", [(s, 2) for s in range(8)] + [pytest.param(1, 3, marks=pytest.mark.slow)]
)
def test_cbs_optimal_rotation(seed, robots):
    inst, best = _tiny(100 + seed, robots, rotation=True)
    res = get("cbs").solve(inst, model="rotation", time_limit=20)
    assert res.status == "solved" and res.plan.model == "rotation"
    assert validate(res.plan, inst).valid
    assert res.soc == best


@pytest.mark.parametrize("seed", range(8))
def test_cbs_optimal_k1(seed):
    inst, best = _tiny(200 + seed, 2 + seed % 2, k=1)
    res = get("cbs").solve(inst, k=1, time_limit=20)
    assert res.status == "solved"
    assert validate(res.plan, inst, k=1).valid
    assert res.soc == best


@pytest.mark.parametrize("heuristic", ["none", "cg", "dg", "wdg"])
@pytest.mark.parametrize("bypass", [True, False])
def test_cbs_variants_agree(heuristic, bypass):
    grid = GridMap.from_ascii("\n".join(["......", ".@..@.", "......", "..@...", "......"]))
    for seed in range(3):
        inst = random_instance(grid, 6, np.random.default_rng(seed))
        ref = get("cbs", heuristic="wdg").solve(inst, time_limit=20)
        res = get("cbs", heuristic=heuristic, bypass=bypass).solve(inst, time_limit=20)
        assert res.status == ref.status == "solved"
        assert res.soc == ref.soc
        assert validate(res.plan, inst).valid


def test_cbs_k2_rotation_valid():
    grid = GridMap.from_ascii("\n".join([".....", ".@.@.", ".....", "....."]))
    inst = random_instance(grid, 4, np.random.default_rng(5), random_headings=True)
    for model in ("standard", "rotation"):
        res = get("cbs").solve(inst, model=model, k=2, time_limit=20)
        assert res.status == "solved"
        assert validate(res.plan, inst, k=2).valid
        pp = get("pp-restarts").solve(inst, model=model, k=2, time_limit=1, seed=0)
        if pp.solved:
            assert res.soc <= pp.soc


def test_cbs_infeasible_and_bad_options():
    grid = GridMap.from_ascii(".@.")
    inst = Instance(grid, [[0, 0]], [[2, 0]])
    assert get("cbs").solve(inst, time_limit=5).status == "infeasible"
    corridor = Instance(GridMap.from_ascii("..."), [[0, 0], [2, 0]], [[2, 0], [0, 0]])
    # unsolvable although each robot can reach its goal alone: CBS cannot prove it, times out
    assert get("cbs").solve(corridor, time_limit=0.3).status == "timeout"
    with pytest.raises(Exception, match="heuristic"):
        get("cbs", heuristic="magic")


def test_split_sound_ranges():
    c = Conflict("vertex", 3, 5, 7, 7, 4, 5)
    assert split(c, 1) == [(3, (0, 7, 4, 5)), (5, (0, 7, 4, 5))]
    e = Conflict("edge", 1, 2, 10, 11, 3, 3)
    assert split(e, 0) == [(1, (1, 10, 11, 3)), (2, (1, 11, 10, 3))]


@pytest.mark.parametrize("side,robots,limit", [(12, 60, 0.5), (24, 250, 1.5)])
def test_cbs_timeout_clean(side, robots, limit):
    # the second: hundreds of conflicts, large conflict graphs (heuristic must stop in time)
    grid = GridMap.from_ascii("\n".join(["." * side] * side))
    inst = random_instance(grid, robots, np.random.default_rng(1))
    t0 = time.perf_counter()
    res = get("cbs").solve(inst, time_limit=limit)
    wall = time.perf_counter() - t0
    assert res.status == "timeout" and res.plan is None
    assert wall < limit * 1.1 + 0.2
    assert res.stats["lower_bound"] >= res.stats["root_soc"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name,agents", [("random-32-32-10", 15), ("room-64-64-16", 12)])
def test_cbs_real_instances_beat_pp_pbs(movingai, name, agents):
    maps = {p.stem for p in (movingai / "maps").glob("*.map")}
    if name not in maps:
        name = "random-64-64-10" if name.startswith("random") else "warehouse-10-20-10-2-1"
    inst = load_instance(
        movingai / "maps" / f"{name}.map", movingai / "scens" / f"{name}-random-1.scen", agents
    )
    res = get("cbs").solve(inst, time_limit=30)
    assert res.status == "solved"
    assert validate(res.plan, inst).valid
    assert res.soc == res.plan.soc
    assert res.soc == res.stats["lower_bound"]
    for other in ("pp", "pbs"):
        r = get(other).solve(inst, time_limit=10, seed=0)
        if r.solved:
            assert res.soc <= r.soc
    rot = get("cbs").solve(inst.subset(6), model="rotation", time_limit=30)
    assert rot.status == "solved" and validate(rot.plan, inst.subset(6)).valid
