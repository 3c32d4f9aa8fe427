"""CBS: optimal against an independent joint-space Dijkstra, valid, and clean timeouts.

The symmetry-reasoning splits (target, corridor, rectangle) are tested here too: each one fires
where it should, keeps the optimum, and agrees with plain CBS.
"""

import functools
import heapq
import itertools
import time

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance, random_instance
from mapf_gym.maps.movingai import load_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get
from mapf_gym.planners.cbs import reasoning_options
from mapf_gym.planners.cbs_core import split
from mapf_gym.planners.cbs_reasoning import (
    FINISH_AFTER,
    FINISH_BY,
    VERTEX,
    VERTEX_FROM,
    Branch,
    CorridorReasoner,
    target_split,
)
from mapf_gym.planners.cbs_rectangle import manhattan_prefix, rectangle_split
from mapf_gym.planners.conflicts import Conflict
from mapf_gym.planners.constraints import ConstraintTable
from mapf_gym.planners.mdd import state_graph
from mapf_gym.planners.search import GridSolver

MAPS = [
    ["...", ".@.", "..."],
    ["....", ".@@.", "...."],
    ["..@.", "....", ".@..", "...."],
    ["...", "...", "..."],
    ["....", ".@@.", "....", ".@@.", "...."],  # two corridors around the blocks
    ["....", "....", "....", "...."],  # open: rectangle conflicts
]
#: The symmetry-reasoning options, each alone, all, and none (CBS before reasoning).
REASONING = {
    "none": reasoning_options(),
    **{name: reasoning_options(name) for name in ("target", "corridor", "rectangle")},
    "all": {},
}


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


@functools.cache
def _tiny(seed, robots, rotation=False, k=0):
    """A solvable random instance and its optimal sum of costs."""
    rng = np.random.default_rng(seed)
    grid = GridMap.from_ascii("\n".join(MAPS[seed % len(MAPS)]))
    while True:
        inst = random_instance(grid, robots, rng, random_headings=rotation)
        best = optimal_soc(inst, rotation, k)
        if best is not None:
            return inst, best


@pytest.mark.parametrize("reasoning", REASONING)
@pytest.mark.parametrize("seed", range(12))
def test_cbs_optimal_standard(seed, reasoning):
    inst, best = _tiny(seed, 2 + seed % 3 if seed % 6 in (0, 1, 3) else 3)  # 4: small maps
    res = get("cbs", **REASONING[reasoning]).solve(inst, time_limit=20)
    assert res.status == "solved"
    assert validate(res.plan, inst).valid
    assert res.soc == best
    assert res.stats["lower_bound"] == best


@pytest.mark.parametrize("reasoning", ["none", "all"])
@pytest.mark.parametrize(
    "seed,robots", [(s, 2) for s in range(8)] + [pytest.param(1, 3, marks=pytest.mark.slow)]
)
def test_cbs_optimal_rotation(seed, robots, reasoning):
    inst, best = _tiny(100 + seed, robots, rotation=True)
    res = get("cbs", **REASONING[reasoning]).solve(inst, model="rotation", time_limit=20)
    assert res.status == "solved" and res.plan.model == "rotation"
    assert validate(res.plan, inst).valid
    assert res.soc == best


@pytest.mark.parametrize("reasoning", REASONING)
@pytest.mark.parametrize("seed", range(8))
def test_cbs_optimal_k1(seed, reasoning):
    inst, best = _tiny(200 + seed, 2 + seed % 2, k=1)
    res = get("cbs", **REASONING[reasoning]).solve(inst, k=1, time_limit=20)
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
    with pytest.raises(ConfigError, match="reasoning"):
        reasoning_options("symmetry")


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
    # one-time kernel loading is not charged to the limit (and is not what this times)
    get("cbs").solve(random_instance(grid, 8, np.random.default_rng(2)), time_limit=limit)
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


CORRIDOR = ["..@@@..", ".......", "..@@@.."]  # rooms joined by a 3-cell corridor (row 1)
#: Hand-made instances, the split each one needs, and its (x, y) starts and goals.
CASES = {
    "corridor": (CORRIDOR, [(0, 1), (6, 1)], [(6, 1), (0, 1)]),
    "rectangle": (["....."] * 5, [(0, 2), (2, 0)], [(4, 3), (3, 4)]),
    "target": (["......", "......"], [(1, 0), (0, 0)], [(2, 0), (5, 0)]),
}


def _case(name):
    rows, starts, goals = CASES[name]
    return Instance(GridMap.from_ascii("\n".join(rows)), starts, goals)


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("reasoning", REASONING)
def test_handmade_cases_optimal(name, reasoning):
    inst = _case(name)
    best = optimal_soc(inst)
    assert best is not None
    opts = {"heuristic": "none", "cat": False, **REASONING[reasoning]}
    res = get("cbs", **opts).solve(inst, time_limit=10)
    assert res.status == "solved" and validate(res.plan, inst).valid
    assert res.soc == best
    used = res.stats[f"{name}_splits"]
    assert (used > 0) == (reasoning in (name, "all"))


#: A 4-cell corridor (row 1, x = 2..5); robot 0's goal is inside it, robot 1 crosses it.
CORRIDOR_TARGET = ["..@@@@..", "........", "..@@@@.."]


@pytest.mark.parametrize("goal_x", [2, 3, 5])
@pytest.mark.parametrize("model,k", [("standard", 0), ("standard", 1), ("rotation", 0)])
def test_corridor_target_split_optimal(goal_x, model, k):
    grid = GridMap.from_ascii("\n".join(CORRIDOR_TARGET))
    inst = Instance(grid, [(0, 1), (7, 1)], [(goal_x, 1), (0, 2)])
    best = optimal_soc(inst, rotation=model == "rotation", k=k)
    plain = get("cbs", **REASONING["none"]).solve(inst, model=model, k=k, time_limit=20)
    res = get("cbs", heuristic="none", **REASONING["corridor"]).solve(
        inst, model=model, k=k, time_limit=20
    )
    assert res.status == plain.status == "solved" and validate(res.plan, inst, k=k).valid
    assert res.soc == plain.soc == best
    assert res.stats["corridor_splits"] > 0


def test_corridor_target_split_branches():
    grid = GridMap.from_ascii("\n".join(CORRIDOR_TARGET))
    succ, cell_of = state_graph(grid.neighbour_array())
    reasoner = CorridorReasoner(grid.neighbour_array(), succ, cell_of, k=0)
    m = np.array([8, 9, 10, 11])  # (0, 1) -> its goal (3, 1), entering at the left end (1, 1)
    o = np.array([15, 14, 13, 12, 11, 10, 9, 8, 16])  # (7, 1) -> across to (0, 2)
    c = Conflict("vertex", 0, 1, 10, 10, 2, 5)
    out = reasoner.target_split(c, (m, o), (8, 15), (11, 16))
    # o reaches the left end (cell 9) at 6 at the earliest, so m, entering there after o
    # left, arrives no earlier than 6 + 1 + 2 = 9; coming from the right end: 6 + 3 = 9.
    # There is no way around the corridor, so o never reaches cell 9 in the second branch.
    assert out == [
        (0, ((FINISH_AFTER, 8, 0, 0),), (), ()),
        (0, ((FINISH_BY, 8, 0, 0),), ((VERTEX_FROM, 11, 8, 0),), ((1, ((VERTEX_FROM, 9, 0, 0),)),)),
    ]
    assert reasoner.target_split(c, (m, o), (8, 15), (20, 16)) is None  # no goal inside


@pytest.mark.parametrize("model,k", [("standard", 0), ("standard", 1), ("rotation", 0)])
def test_reasoning_agrees_with_plain_cbs(model, k):
    rows = ["......@.", ".@@.....", "......@.", "@..@@...", "........"]
    grid = GridMap.from_ascii("\n".join(rows))
    used = 0
    for seed in range(4):
        inst = random_instance(grid, 7, np.random.default_rng(seed), random_headings=True)
        ref = get("cbs", **REASONING["none"]).solve(inst, model=model, k=k, time_limit=20)
        res = get("cbs").solve(inst, model=model, k=k, time_limit=20)
        assert res.status == ref.status == "solved"
        assert res.soc == ref.soc
        assert validate(res.plan, inst, k=k).valid
        used += sum(v for key, v in res.stats.items() if key.endswith("_splits"))
    assert used > 0


def test_target_split_branches():
    c = Conflict("target", 2, 5, 9, 9, 7, 7)
    # 'a' finishes after 8, or it finishes by 8 and nobody (not only 'b') is at 9 from 7 on
    assert target_split(c, arrival_a=4, k=1) == [
        (2, ((FINISH_AFTER, 8, 0, 0),), (), ()),
        (2, ((FINISH_BY, 8, 0, 0),), ((VERTEX_FROM, 9, 7, 0),), ()),
    ]
    assert target_split(c, arrival_a=9, k=1) is None  # 'a' still moving then: no target split
    assert target_split(Conflict("vertex", 2, 5, 9, 9, 7, 7), 4, 0) is None


def test_table_finish_after_and_vertex_from():
    grid = GridMap.from_ascii("....")
    inst = Instance(grid, [(0, 0)], [(1, 0)])
    solver = GridSolver(inst)
    table = ConstraintTable(grid)
    table.add_finish_after(4)
    table.add_vertex(0, 1, 6)  # the start is closed: it must wait somewhere else
    path = solver.plan(0, table).path
    assert path.arrival == 5 and path.cells[1] == 1  # it may sit on its goal before finishing
    table.remove_vertex(0, 1, 6)
    table.add_finish_after(4, sign=-1)
    assert solver.plan(0, table).path.arrival == 1
    table.add_vertex_from(1, 3)
    assert solver.plan(0, table).status == "infeasible"  # its goal is closed for good
    table.add_vertex_from(1, 3, sign=-1)
    with pytest.raises(ValueError):
        table.add_finish_after(2, sign=-1)


def test_corridor_chain_and_split():
    grid = GridMap.from_ascii("\n".join(CORRIDOR))
    succ, cell_of = state_graph(grid.neighbour_array())
    reasoner = CorridorReasoner(grid.neighbour_array(), succ, cell_of, k=0)
    interior, end0, end1 = reasoner.chain(9)  # (2, 1)
    assert sorted(interior.tolist()) == [9, 10, 11] and {end0, end1} == {8, 12}
    assert reasoner.chain(8) is None  # a junction
    a = np.array([7, 8, 9, 10, 11, 12, 13])
    b = np.array([13, 12, 11, 10, 9, 8, 7])
    c = Conflict("vertex", 0, 1, 10, 10, 3, 3)
    out = reasoner.split(c, (a, b), (7, 13))
    # 4 moves through; each can reach its exit at 5 at the earliest, and no detour exists:
    # whoever goes second reaches its exit after 5 + 4, so one of them is not there by 9
    assert out == [Branch(0, ((VERTEX, 12, 0, 9),)), Branch(1, ((VERTEX, 8, 0, 9),))]
    inside_start = reasoner.split(c, (a[2:], b), (9, 13))
    assert inside_start is None


def test_rectangle_split_barriers():
    width = 5
    a = np.array([10, 11, 12, 17, 18, 19, 24])  # (0,2) -> (4,4): east twice, south, ...
    b = np.array([2, 7, 12, 13, 18, 23, 24])
    assert manhattan_prefix(a, width) == 6 and manhattan_prefix(np.array([0, 0, 1]), 5) == 0
    c = Conflict("vertex", 0, 1, 12, 12, 2, 2)
    out = rectangle_split(c, (a, b), width, 5)
    assert out is not None
    (ra, cons_a, *_), (rb, cons_b, *_) = out
    assert (ra, rb) == (0, 1)
    assert all(kind == VERTEX and t0 == t1 for kind, _, t0, t1 in cons_a + cons_b)
    # every barrier cell carries the time a Manhattan path from the start reaches it
    for cons, start in ((cons_a, (0, 2)), (cons_b, (2, 0))):
        for _, cell, t, _ in cons:
            assert t == abs(cell % width - start[0]) + abs(cell // width - start[1])
    assert rectangle_split(Conflict("vertex", 0, 1, 12, 12, 2, 3), (a, b), width, 5) is None


@pytest.mark.parametrize("low_level", ["astar", "sipp"])
@pytest.mark.parametrize(
    ("model", "k", "seed"),
    [("standard", 0, s) for s in range(3)]
    + [("rotation", 0, 100 + s) for s in range(3)]
    + [("standard", 1, 200 + s) for s in range(3)],
)
def test_cbs_optimal_on_each_low_level(low_level, model, k, seed):
    inst, best = _tiny(seed, 2 + seed % 2, rotation=model == "rotation", k=k)
    res = get("cbs", low_level=low_level).solve(inst, model=model, k=k, time_limit=20)
    assert res.status == "solved" and res.soc == best
    assert validate(res.plan, inst, k=k).valid
    assert (res.stats["sipp_calls"] > 0) == (low_level == "sipp")


#: Two robots on an open 6x6 grid whose starts lie one anti-diagonal apart: at k >= 1 one
#: follows the other across a rectangle (a k-robust rectangle conflict); and a pair on one
#: anti-diagonal, whose k-robust barriers span two timesteps.
FOLLOWING = {
    "west": ([(1, 2), (0, 2)], [(3, 5), (4, 5)]),
    "south": ([(1, 3), (1, 4)], [(5, 2), (5, 1)]),
    "corner": ([(1, 5), (2, 5)], [(5, 3), (5, 0)]),
    "diagonal": ([(0, 2), (2, 0)], [(4, 3), (3, 4)]),  # one anti-diagonal: barriers [t, t + 1]
}


@pytest.mark.parametrize("name", sorted(FOLLOWING))
@pytest.mark.parametrize("k", [1, 2])
def test_krobust_rectangle_split_optimal(name, k):
    inst = Instance(GridMap.from_ascii("\n".join(["......"] * 6)), *FOLLOWING[name])
    opts = {"heuristic": "none", "cat": False}
    plain = get("cbs", **opts, **REASONING["none"]).solve(inst, k=k, time_limit=20)
    res = get("cbs", **opts, **REASONING["rectangle"]).solve(inst, k=k, time_limit=20)
    assert res.status == plain.status == "solved" and validate(res.plan, inst, k=k).valid
    assert res.soc == plain.soc
    if k == 1:
        assert res.soc == optimal_soc(inst, k=1)
    assert res.stats["rectangle_splits"] > 0
    assert get("cbs").solve(inst, k=k, time_limit=20).soc == res.soc


def test_krobust_rectangle_split_offset_starts():
    width = 6
    a = np.array([13, 19, 25, 31, 32, 33])  # (1, 2) south to (1, 5), then east to (3, 5)
    b = np.array([12, 18, 24, 30, 31, 32, 33, 34])  # (0, 2), one diagonal behind, to (4, 5)
    c = Conflict("vertex", 0, 1, 31, 31, 3, 4)  # b enters (1, 5) one step after a
    assert rectangle_split(c, (a, b), width, 6, k=0) is None  # starts not on one diagonal
    out = rectangle_split(c, (a, b), width, 6, k=1)
    assert out is not None and {out[0][0], out[1][0]} == {0, 1}
    for robot, cons, *_ in out:
        start = (int((a, b)[robot][0]) % width, int((a, b)[robot][0]) // width)
        for kind, cell, t0, t1 in cons:
            assert kind == VERTEX and t0 == t1
            assert t0 == abs(cell % width - start[0]) + abs(cell // width - start[1])


def test_grown_rectangle_split():
    width = 6
    a = np.array([6, 7, 8, 9, 15, 21, 27])  # (0, 1): east to (3, 1), south to (3, 4)
    b = np.array([1, 7, 13, 19, 20, 21, 22])  # (1, 0): south to (1, 3), east to (4, 3)
    c = Conflict("vertex", 0, 1, 7, 7, 1, 1)
    assert rectangle_split(c, (a, b), width, 6, k=1) is None  # exits not past each other
    # Rg grows from (1, 1) to (3, 3): a's barrier is column 3, b's row 3, each over [t, t + 1]
    assert rectangle_split(c, (a, b), width, 6, k=1, grown=True) == [
        Branch(0, ((VERTEX, 9, 3, 4), (VERTEX, 15, 4, 5), (VERTEX, 21, 5, 6))),
        Branch(1, ((VERTEX, 19, 3, 4), (VERTEX, 20, 4, 5), (VERTEX, 21, 5, 6))),
    ]
    assert rectangle_split(c, (a, b), width, 6, k=0, grown=True)[0][1][0] == (VERTEX, 9, 3, 3)
