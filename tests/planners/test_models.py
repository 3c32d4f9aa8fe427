"""Models and conflict detection, checked against the independent validator."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.plan import validate
from mapf_gym.planners import (
    MAPFModel,
    RotationModel,
    StandardModel,
    available_models,
    get,
    get_model,
)
from mapf_gym.planners.conflict_index import ConflictIndex
from mapf_gym.planners.conflicts import find_conflicts, first_conflict
from mapf_gym.planners.constraints import GridPath

GRID = GridMap.from_ascii(
    """
    .....
    .@...
    .....
    ...@.
    """
)


def _random_walks(rng: np.random.Generator, n: int) -> list[np.ndarray] | None:
    free = GRID.free_cells()
    w = GRID.width
    starts = free[rng.choice(len(free), n, replace=False)]
    walks = []
    for x, y in starts.tolist():
        cells = [y * w + x]
        for _ in range(int(rng.integers(0, 9))):
            cx, cy = cells[-1] % w, cells[-1] // w
            opts = [(cx, cy)] + GRID.neighbours(cx, cy)
            nx, ny = opts[int(rng.integers(len(opts)))]
            cells.append(ny * w + nx)
        walks.append(np.array(cells, dtype=np.int64))
    ends = [int(c[-1]) for c in walks]
    return walks if len(set(ends)) == n else None


def _as_instance_and_plan(walks, model):
    w = GRID.width
    starts = [(int(c[0]) % w, int(c[0]) // w) for c in walks]
    goals = [(int(c[-1]) % w, int(c[-1]) // w) for c in walks]
    inst = Instance(GRID, starts, goals)
    paths = [GridPath(c, c) for c in walks]
    return inst, paths, model.to_plan(paths, inst)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_conflicts_agree_with_validator(k):
    rng = np.random.default_rng(k)
    model = StandardModel(k)
    checked = with_conflict = 0
    while checked < 300:
        walks = _random_walks(rng, int(rng.integers(2, 5)))
        if walks is None:
            continue
        checked += 1
        inst, paths, plan = _as_instance_and_plan(walks, model)
        found = model.find_conflicts(paths)
        report = validate(plan, inst, k=k)
        assert bool(found) == (not report.valid), (walks, found, report.errors)
        with_conflict += bool(found)
        # every reported conflict is real: the two robots' cells/times match the definition
        for c in found:
            pa, pb = walks[c.a], walks[c.b]
            at = lambda p, t: int(p[min(t, len(p) - 1)])  # noqa: E731
            if c.kind == "edge":
                assert at(pa, c.t_a) == c.cell and at(pa, c.t_a + 1) == c.cell2
                assert at(pb, c.t_b) == c.cell2 and at(pb, c.t_b + 1) == c.cell
            else:
                assert at(pa, c.t_a) == c.cell == at(pb, c.t_b) and abs(c.t_a - c.t_b) <= k
                moved = np.flatnonzero(pa != pa[-1])
                arrival = int(moved[-1]) + 1 if len(moved) else 0
                assert (c.kind == "target") == (c.t_a > arrival and at(pa, c.t_a) == pa[-1])
        # the per-robot index agrees with pairwise checks, and gives the earliest time
        index = model.conflict_index(inst)
        index.sync(paths)
        for i in range(len(paths)):
            robots, times = index.conflicting(i)
            expect = [
                j for j in range(len(paths)) if j != i and first_conflict(walks[i], walks[j], k)
            ]
            assert robots.tolist() == expect
            for j, t in zip(robots.tolist(), times.tolist()):
                assert t == first_conflict(walks[i], walks[j], k).time
    assert 30 < with_conflict < 290  # both outcomes exercised


def test_edge_conflicts_with_many_robots_on_one_edge():
    a, b = np.array([0, 1]), np.array([1, 0])
    found = find_conflicts([a, a.copy(), b, b.copy()])
    edges = {(c.a, c.b) for c in found if c.kind == "edge"}
    assert edges == {(0, 2), (0, 3), (1, 2), (1, 3)}


def test_target_conflict_kind():
    # robot 0 parks at cell 1 from time 1; robot 1 passes cell 1 at time 3
    found = find_conflicts([np.array([0, 1]), np.array([4, 3, 2, 1, 0])])
    assert found[0].kind == "target" and found[0].a == 0 and found[0].t_a == 3


def test_conflict_index_grows_and_sync_tracks_objects():
    idx = ConflictIndex(2, 0, np.array([0, 9]))
    long = np.arange(40) % 10
    p0, p1 = GridPath(long, long), GridPath(np.array([9]), np.array([9]))
    idx.sync([p0, p1])
    robots, times = idx.conflicting(0)
    assert robots.tolist() == [1] and times.tolist() == [9]


def test_to_robot_path_headings():
    inst = Instance(GRID, [[0, 0]], [[1, 0]])
    model = RotationModel()
    # north at (0,0), turn right -> east, forward to (1,0)
    states = np.array([0 * 4 + 0, 0 * 4 + 1, 1 * 4 + 1])
    plan = model.to_plan([GridPath(states, states // 4)], inst)
    assert plan.paths[0].headings.tolist() == [0, 1, 1]
    assert plan.paths[0].cells.tolist() == [[0, 0], [0, 0], [1, 0]]
    assert validate(plan, inst).valid and plan.model == "rotation"


def test_get_model():
    assert isinstance(get_model("standard", k=2), StandardModel)
    assert get_model("rotation").k == 0
    assert {"standard", "rotation", "kinodynamic"} <= set(available_models())
    with pytest.raises(ConfigError, match="unknown MAPF model"):
        get_model("teleport")
    with pytest.raises(ConfigError):
        StandardModel(k=0.5)


def test_conflict_pairs_match_find_conflicts():
    rng = np.random.default_rng(5)
    for k in (0, 1):
        model = StandardModel(k)
        for _ in range(100):
            walks = _random_walks(rng, 4)
            if walks is None:
                continue
            paths = [GridPath(c, c) for c in walks]
            best = {}
            for c in model.find_conflicts(paths):
                pair = (min(c.a, c.b), max(c.a, c.b))
                best[pair] = min(best.get(pair, c.time), c.time)
            a, b, t = model.conflict_pairs(paths)
            assert dict(zip(zip(a.tolist(), b.tolist()), t.tolist())) == best


class _GenericStandard(StandardModel):
    """The standard model with the ABC's generic (pairwise) conflict machinery."""

    conflict_index = MAPFModel.conflict_index
    conflict_pairs = MAPFModel.conflict_pairs
    conflicting_agents = MAPFModel.conflicting_agents


def test_planners_run_on_the_generic_model_api():
    rng = np.random.default_rng(8)
    inst = random_instance(GRID, 6, rng)
    generic, fast = _GenericStandard(k=1), StandardModel(k=1)
    for name in ("pp", "pbs"):
        a = get(name).solve(inst, model=generic, time_limit=10, seed=2)
        b = get(name).solve(inst, model=fast, time_limit=10, seed=2)
        assert a.status == b.status
        if a.solved:
            assert validate(a.plan, inst, k=1).valid and a.soc == b.soc
    paths = [GridPath(c, c) for c in (np.array([0, 1]), np.array([1, 0]), np.array([9]))]
    assert generic.conflicting_agents(paths, 0).tolist() == [1]
    assert fast.conflicting_agents(paths, 0).tolist() == [1]
