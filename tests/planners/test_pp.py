"""Prioritized planning and its anytime restart variant."""

from __future__ import annotations

import time

import numpy as np
import pytest

from mapf_gym.maps import GridMap, Instance, load_instance, random_instance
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


def _scen(movingai, name, n):
    return load_instance(
        movingai / "maps" / f"{name}.map", movingai / "scens" / f"{name}-random-1.scen", n
    )


@pytest.mark.parametrize("planner", ["pp", "pp-restarts"])
@pytest.mark.parametrize("model", ["standard", "rotation"])
@pytest.mark.parametrize("k", [0, 1, 2])
def test_valid_on_small_maps(planner, model, k):
    rng = np.random.default_rng(k)
    solved = 0
    for trial in range(6):
        inst = random_instance(OPEN, 5, rng, random_headings=model == "rotation")
        opts = {"max_restarts": 5} if planner == "pp-restarts" else {}
        res = get(planner, **opts).solve(inst, model=model, k=k, time_limit=10, seed=trial)
        assert res.status in ("solved", "failed"), res
        if res.solved:
            solved += 1
            report = validate(res.plan, inst, k=k)
            assert report.valid, report.errors
            assert res.soc == report.soc and res.plan.model == model
            assert res.plan.has_headings == (model == "rotation")
    assert solved >= 3


@pytest.mark.parametrize("model", ["standard", "rotation"])
@pytest.mark.parametrize("k", [0, 1, 2])
def test_valid_on_movingai(movingai, model, k):
    inst = _scen(movingai, "random-64-64-10", 40)
    res = get("pp-restarts", max_restarts=20).solve(inst, model=model, k=k, time_limit=20)
    assert res.solved, res.stats
    assert validate(res.plan, inst, k=k).valid


@pytest.mark.parametrize("order", ["random", "shortest", "longest", "index"])
def test_orders_and_seed_reproducibility(movingai, order):
    inst = _scen(movingai, "warehouse-10-20-10-2-1", 50)
    a = get("pp", order=order).solve(inst, time_limit=20, seed=7)
    b = get("pp", order=order).solve(inst, time_limit=20, seed=7)
    assert a.solved and validate(a.plan, inst).valid
    assert all(np.array_equal(p.cells, q.cells) for p, q in zip(a.plan, b.plan))


def test_random_order_depends_on_seed(movingai):
    inst = _scen(movingai, "random-64-64-10", 60)
    socs = {get("pp").solve(inst, time_limit=20, seed=s).soc for s in range(4)}
    assert len(socs) > 1


def test_restarts_improve_and_yield_each_improvement(movingai):
    inst = _scen(movingai, "random-64-64-10", 80)
    sols = list(get("pp-restarts").iter_solutions(inst, time_limit=2.0, seed=1))
    assert sols and all(s.solved and s.elapsed is not None for s in sols)
    socs = [s.soc for s in sols]
    assert socs == sorted(socs, reverse=True) and len(set(socs)) == len(socs)
    assert [s.elapsed for s in sols] == sorted(s.elapsed for s in sols)
    final = get("pp-restarts").solve(inst, time_limit=2.0, seed=1)
    assert final.soc <= socs[0] and final.stats["restarts"] >= 1
    assert final.soc >= final.stats["lower_bound"]
    assert validate(final.plan, inst).valid


def test_restarts_stop_at_lower_bound():
    inst = Instance(OPEN, [[0, 0], [7, 4]], [[3, 0], [4, 4]])
    t0 = time.perf_counter()
    res = get("pp-restarts").solve(inst, time_limit=30)
    assert res.solved and res.soc == res.stats["lower_bound"] == 6
    assert time.perf_counter() - t0 < 5


def test_swap_in_corridor_fails_cleanly():
    inst = Instance(GridMap.from_ascii("...."), [[0, 0], [3, 0]], [[3, 0], [0, 0]])
    res = get("pp").solve(inst, time_limit=5)
    assert res.status == "failed" and res.plan is None and "failed_robot" in res.stats
    t0 = time.perf_counter()
    res = get("pp-restarts").solve(inst, time_limit=0.5)
    assert res.status == "timeout" and res.plan is None
    assert time.perf_counter() - t0 < 1.0


def test_unreachable_goal_is_infeasible():
    grid = GridMap.from_ascii("..@..")
    inst = Instance(grid, [[0, 0]], [[4, 0]])
    for name in ("pp", "pp-restarts"):
        res = get(name).solve(inst, time_limit=5)
        assert res.status == "infeasible" and res.stats["unreachable_robot"] == 0


def test_timeout_is_honoured(movingai):
    inst = _scen(movingai, "warehouse-10-20-10-2-1", 400)
    for limit in (0.05, 0.3):
        t0 = time.perf_counter()
        res = get("pp").solve(inst, time_limit=limit)
        wall = time.perf_counter() - t0
        if res.status == "timeout":
            assert res.runtime <= limit * 1.3 + 0.05
        assert wall < limit * 2 + 1.0
