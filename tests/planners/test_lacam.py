"""LaCAM*: valid plans, anytime improvements, completeness (infeasibility proofs), seeds."""

from __future__ import annotations

import time

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get

OPEN = GridMap.from_ascii(
    """
    ........
    .@@..@@.
    ........
    ..@..@..
    ........
    """
)
#: A corridor with one side pocket: two robots must pass each other via the pocket.
POCKET = GridMap.from_ascii(
    """
    ..@...
    ......
    """.replace("\n    ", "\n").strip()
)


def _checked(res, inst):
    assert res.status == "solved" and res.planner == "lacam" and res.plan.model == "standard"
    report = validate(res.plan, inst)
    assert report.valid, report.errors[:3]
    assert res.soc == report.soc and res.soc >= res.stats["lower_bound"]
    return res


@pytest.mark.parametrize("robots", [1, 6, 20])
@pytest.mark.parametrize("seed", range(4))
def test_valid_on_small_maps(robots, seed):
    inst = random_instance(OPEN, robots, np.random.default_rng(seed))
    _checked(get("lacam", refine=False).solve(inst, time_limit=10, seed=seed), inst)


def test_dense_instance_needs_search():
    # 30 robots on 36 free cells: PIBT alone livelocks, the configuration search finishes
    grid = GridMap.from_ascii("\n".join(["......"] * 6))
    for seed in range(3):
        inst = random_instance(grid, 30, np.random.default_rng(seed))
        res = _checked(get("lacam", refine=False).solve(inst, time_limit=20, seed=seed), inst)
        assert res.stats["high_level_nodes"] > 1


def test_swap_in_corridor():
    # robots at both ends of a corridor swap sides through the one junction
    grid = GridMap.from_ascii("@@.@@@\n......")
    inst = Instance(grid, [[0, 1], [5, 1]], [[5, 1], [0, 1]])
    _checked(get("lacam").solve(inst, time_limit=10, seed=0), inst)


def test_anytime_improves_and_ends_optimal():
    inst = random_instance(GridMap.from_ascii("...\n...\n..."), 4, np.random.default_rng(3))
    out = list(get("lacam").iter_solutions(inst, time_limit=20, seed=1))
    socs = [r.soc for r in out]
    assert socs and all(a > b for a, b in zip(socs, socs[1:]))
    assert all(a.elapsed <= b.elapsed for a, b in zip(out, out[1:]))
    for r in out:
        _checked(r, inst)
    final = get("lacam").solve(inst, time_limit=20, seed=1)
    assert final.stats["optimal"] and final.soc == socs[-1]
    # sum of loss optimal: never below the optimal sum of costs of CBS minus goal returns
    best = get("cbs").solve(inst, time_limit=20)
    assert final.stats["loss"] <= best.soc <= final.soc


def test_proves_infeasibility():
    # each goal is reachable alone, but two robots cannot swap in a dead-end corridor
    inst = Instance(GridMap.from_ascii("..."), [[0, 0], [1, 0]], [[1, 0], [0, 0]])
    res = get("lacam").solve(inst, time_limit=10)
    assert res.status == "infeasible" and res.plan is None
    unreachable = Instance(GridMap.from_ascii("..@.."), [[0, 0]], [[4, 0]])
    res = get("lacam").solve(unreachable, time_limit=10)
    assert res.status == "infeasible" and res.stats["unreachable_robot"] == 0


def test_same_seed_same_plans():
    inst = random_instance(OPEN, 20, np.random.default_rng(9))
    runs = [list(get("lacam", max_nodes=3000).iter_solutions(inst, time_limit=20, seed=s))
            for s in (4, 4)]  # fmt: skip
    assert [r.soc for r in runs[0]] == [r.soc for r in runs[1]]
    for pa, pb in zip(runs[0][-1].plan.paths, runs[1][-1].plan.paths):
        assert np.array_equal(pa.cells, pb.cells)


def test_time_limit_and_node_limit():
    inst = random_instance(GridMap.from_ascii("\n".join(["." * 12] * 12)), 60,
                           np.random.default_rng(2))  # fmt: skip
    t0 = time.perf_counter()
    res = get("lacam").solve(inst, time_limit=0.5, seed=0)
    assert time.perf_counter() - t0 < 1.5
    _checked(res, inst)
    capped = get("lacam", max_nodes=1).solve(inst, time_limit=5, seed=0)
    assert capped.status == "failed" and capped.stats["node_limit_hit"]


def test_rejects_other_models():
    inst = random_instance(OPEN, 3, np.random.default_rng(0))
    for model, k in (("rotation", 1), ("standard", 1)):
        with pytest.raises(ConfigError, match="standard and rotation models with k = 0"):
            get("lacam").solve(inst, model=model, k=k, time_limit=5)
    with pytest.raises(ConfigError, match="max_nodes"):
        get("lacam", max_nodes=0)
    with pytest.raises(ConfigError, match="restart"):
        get("lacam", restart=1.0)


@pytest.mark.parametrize("restart", [0.0, 0.5])
def test_restarts_keep_plans_valid(restart):
    inst = random_instance(OPEN, 12, np.random.default_rng(5))
    out = list(get("lacam", restart=restart, max_nodes=2000).iter_solutions(inst, time_limit=5))
    assert out and all(a.soc > b.soc for a, b in zip(out, out[1:]))
    for r in out:
        _checked(r, inst)


def test_distance_tables_are_bounded(monkeypatch):
    monkeypatch.setattr("mapf_gym.planners.lacam.MAX_DISTANCE_ENTRIES", 100)
    inst = random_instance(OPEN, 3, np.random.default_rng(0))  # 3 robots x 40 cells
    with pytest.raises(ConfigError, match="one distance table per robot: 3 robots x 40 states"):
        get("lacam").solve(inst, time_limit=5)
