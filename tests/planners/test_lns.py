"""MAPF-LNS: valid strictly improving plans, reproducible, clean timeouts."""

import time

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance, random_instance
from mapf_gym.maps.movingai import load_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get


def _instance(seed=0, robots=40):
    rows = ["." * 16] * 16
    rows[5] = "...@@@@@@@@@...."
    rows[10] = "....@@@@@@@@@@.."
    grid = GridMap.from_ascii("\n".join(rows))
    return random_instance(grid, robots, np.random.default_rng(seed))


def _run(inst, seed, iters, **kw):
    lns = get("lns", max_iterations=iters, **kw)
    return list(lns.iter_solutions(inst, time_limit=30, seed=seed))


@pytest.mark.parametrize("model,k", [("standard", 0), ("standard", 1), ("rotation", 0)])
def test_lns_improves_validly(model, k):
    inst = _instance(1)
    lns = get("lns", max_iterations=300)
    out = list(lns.iter_solutions(inst, model=model, k=k, time_limit=30, seed=3))
    assert len(out) >= 2  # the initial PP plan and at least one improvement
    socs = [r.soc for r in out]
    assert all(a > b for a, b in zip(socs, socs[1:]))
    times = [r.elapsed for r in out]
    assert all(a <= b for a, b in zip(times, times[1:]))
    for r in out:
        assert r.status == "solved" and r.planner == "lns" and r.plan.model == model
        assert validate(r.plan, inst, k=k).valid
        assert r.plan.soc == r.soc
    assert socs[-1] >= out[-1].stats["lower_bound"]


def test_lns_same_seed_same_sequence():
    inst = _instance(2)
    a = _run(inst, 7, 150)
    b = _run(inst, 7, 150)
    assert [r.soc for r in a] == [r.soc for r in b]
    for ra, rb in zip(a, b):
        assert all(
            np.array_equal(pa.cells, pb.cells) for pa, pb in zip(ra.plan.paths, rb.plan.paths)
        )
    c = _run(inst, 8, 150)
    assert [r.soc for r in c] != [r.soc for r in a] or c[0].soc != a[0].soc or len(c) != len(a)


@pytest.mark.parametrize("heuristic", ["random", "agent", "intersection"])
def test_lns_each_heuristic(heuristic):
    inst = _instance(3)
    res = get("lns", heuristics=[heuristic], max_iterations=200).solve(inst, time_limit=30, seed=1)
    assert res.status == "solved" and validate(res.plan, inst).valid
    assert res.stats["iterations"] == 200
    assert res.soc <= res.stats["initial_soc"]


def test_lns_solve_is_best_and_timeout_clean():
    inst = _instance(4, robots=80)
    limit = 0.8
    t0 = time.perf_counter()
    res = get("lns").solve(inst, time_limit=limit, seed=0)
    wall = time.perf_counter() - t0
    assert wall < limit * 1.1 + 0.2
    assert res.status == "solved" and validate(res.plan, inst).valid
    assert res.soc <= res.stats["initial_soc"]
    assert res.runtime <= wall


def test_lns_stops_at_lower_bound_and_infeasible():
    inst = Instance(GridMap.from_ascii("....\n...."), [[0, 0], [0, 1]], [[3, 0], [3, 1]])
    res = get("lns").solve(inst, time_limit=10, seed=0)
    assert res.soc == res.stats["lower_bound"] == 6 and res.runtime < 5
    blocked = Instance(GridMap.from_ascii(".@."), [[0, 0]], [[2, 0]])
    assert get("lns").solve(blocked, time_limit=1).status == "infeasible"


def test_lns_bad_options():
    bad = (
        {"neighbourhood_size": 1}, {"heuristics": ["nope"]}, {"reaction": 0.0},
        {"expansion_limit": 0}, {"repair_expansion_limit": 0},
    )  # fmt: skip
    for opts in bad:
        with pytest.raises(ConfigError):
            get("lns", **opts)


def test_lns_repair_budget_rejects_repairs_over_it():
    inst = _instance(3)
    res = get("lns", max_iterations=40, repair_expansion_limit=1).solve(inst, seed=1)
    assert res.stats["repair_failed"] > 0 and res.stats["improved"] == 0
    assert res.soc == res.stats["initial_soc"] and validate(res.plan, inst).valid
    free = get("lns", max_iterations=40, repair_expansion_limit=None).solve(inst, seed=1)
    assert free.stats["repair_failed"] == 0 and free.soc < res.soc


@pytest.mark.slow
def test_lns_real_instance(movingai):
    inst = load_instance(
        movingai / "maps" / "random-64-64-10.map",
        movingai / "scens" / "random-64-64-10-random-1.scen",
        150,
    )
    out = list(get("lns").iter_solutions(inst, time_limit=4, seed=0))
    assert out[-1].soc < out[0].soc
    assert validate(out[-1].plan, inst).valid
    assert out[-1].elapsed <= 4.2


def test_lns_initial_plan_reorders_failed_robots():
    # robot 0 parked at (2, 0) would wall robot 1 off from its goal: 1 must be planned first
    inst = Instance(GridMap.from_ascii("....\n@.@@"), [[0, 0], [3, 0]], [[2, 0], [0, 0]])
    tries = []
    for seed in range(6):
        res = get("lns", max_iterations=0).solve(inst, time_limit=10, seed=seed)
        assert res.status == "solved" and validate(res.plan, inst).valid
        tries.append(res.stats["initial_tries"])
    assert max(tries) == 2 and min(tries) == 1
