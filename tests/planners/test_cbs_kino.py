"""CBS on the kinodynamic model: valid, no costlier than any priority order, k > 0 only."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.plan import validate
from mapf_gym.planners import get
from mapf_gym.planners.kino_intervals import KinoTable
from mapf_gym.planners.models import get_model
from mapf_gym.planners.pp import plan_in_order

GRID = GridMap.from_ascii("......\n.@@.@.\n......\n.@....")
K = 0.5


def _best_priority_order(inst: Instance) -> float:
    """The least sum of arrival times over every priority order of prioritized planning."""
    solver = get_model("kinodynamic", k=K).solver(inst)
    best = math.inf
    for order in itertools.permutations(range(inst.num_robots)):
        paths, status, _ = plan_in_order(solver, order, inst.num_robots, time.perf_counter() + 30)
        if paths is not None:
            best = min(best, sum(p.cost for p in paths))
    return best


@pytest.mark.parametrize("seed", [0, 1, 4, 5])
def test_optimal_against_every_priority_order(seed):
    inst = random_instance(GRID, 3, np.random.default_rng(seed))
    res = get("cbs").solve(inst, model="kinodynamic", k=K, time_limit=60)
    assert res.status == "solved" and res.plan.model == "kinodynamic"
    report = validate(res.plan, inst, k=K)
    assert report.valid, report.errors[:3]
    assert res.soc == pytest.approx(report.soc)
    assert res.soc <= _best_priority_order(inst) + 1e-6  # an optimal plan is never costlier
    pbs = get("pbs").solve(inst, model="kinodynamic", k=K, time_limit=30)
    assert pbs.status != "solved" or res.soc <= pbs.soc + 1e-6  # PBS is incomplete
    assert res.stats["lower_bound"] == pytest.approx(res.soc)


def test_head_on_needs_a_split():
    # two robots cross a corridor with a side pocket: one must wait in the pocket
    grid = GridMap.from_ascii("..@...\n......")
    inst = Instance(grid, [[0, 1], [5, 1]], [[5, 1], [0, 1]], start_headings=[1, 3])
    res = get("cbs").solve(inst, model="kinodynamic", k=K, time_limit=60)
    assert res.status == "solved" and validate(res.plan, inst, k=K).valid
    assert res.stats["high_level_nodes"] >= 1
    assert res.soc > sum(get_model("kinodynamic", k=K).solver(inst).shortest_cost(i)
                         for i in range(2))  # fmt: skip


def test_needs_a_positive_margin_and_keeps_the_time_limit():
    inst = random_instance(GRID, 3, np.random.default_rng(0))
    with pytest.raises(ConfigError, match="needs a safety margin k > 0 s"):
        get("cbs").solve(inst, model="kinodynamic", k=0, time_limit=5)
    dense = random_instance(GridMap.from_ascii("....\n....\n...."), 9, np.random.default_rng(1))
    t0 = time.perf_counter()
    res = get("cbs").solve(dense, model="kinodynamic", k=K, time_limit=1.0)
    assert time.perf_counter() - t0 < 3.0
    assert res.status in ("solved", "timeout")
    if res.status == "timeout":
        assert res.plan is None and res.stats["lower_bound"] > 0


def test_blocked_windows_in_the_table():
    table = KinoTable(4, k=0.5)
    table.block(2, 1.0, 2.0)
    table.block(2, 5.0, 6.0)
    assert table.safe_intervals(2) == [(-math.inf, 1.0), (2.0, 5.0), (6.0, math.inf)]
    with pytest.raises(ConfigError, match="empty"):
        table.block(1, 3.0, 3.0)
