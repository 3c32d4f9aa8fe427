"""Every executor on every third-party plan with up to 100 robots: safe, and never slower."""

from __future__ import annotations

import pytest

from mapf_gym.execution import execute
from mapf_gym.sim import RandomDelay

MAPS = ("den312d", "empty-32-32", "maze-32-32-4", "random-64-64-10", "room-64-64-16")
#: The plans of ../shared/smart-plans with up to 100 robots (see its README).
NAMES = [
    f"{m}-random-1-{n}.paths.txt" for m in (*MAPS, "warehouse-10-20-10-2-1") for n in (20, 50, 100)
]


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_switching_executors_are_safe_under_random_delays(smart_plan, name):
    """Random delays, two seeds: completed, zero robot-robot contacts.

    ``adg`` under random delays is covered by ``test_smart_plans_execution.py``.
    """
    plan, inst = smart_plan(name)
    for seed in (0, 1):
        for executor in ("btpg", "stpg"):
            res = execute(
                plan, inst, uncertainty=RandomDelay(0.05, 5.0), seed=seed, executor=executor
            )
            where = f"{name} {executor} seed {seed}: {res.message}"
            assert res.status == "completed" and res.contacts == 0, where
            assert res.min_separation >= 0.35, where


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_switching_executors_are_no_slower_than_adg_without_uncertainty(smart_plan, name):
    """With no uncertainty, btpg and stpg finish no later than adg (AET)."""
    plan, inst = smart_plan(name)
    adg = execute(plan, inst, seed=0)
    for executor in ("btpg", "stpg"):
        res = execute(plan, inst, seed=0, executor=executor)
        assert res.status == "completed" and res.contacts == 0, executor
        assert res.aet <= adg.aet + 1e-9, executor
