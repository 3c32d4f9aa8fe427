"""The ``btpg`` rule for passes against the plan (``reverse_margin``), on executors."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.adg import PairState
from mapf_gym.errors import ConfigError
from mapf_gym.execution import execute, make_executor
from mapf_gym.sim import RandomDelay

PLAN = "room-64-64-16-random-1-20.paths.txt"


def test_reverse_margin_is_checked_and_passed_to_every_passing_executor(smart_plan):
    plan, inst = smart_plan(PLAN)
    with pytest.raises(ConfigError, match="reverse_margin"):
        make_executor(plan, inst, executor="btpg", executor_options={"reverse_margin": -1})
    for name in ("btpg", "stpg", "claim"):
        ex = make_executor(plan, inst, executor=name)
        assert ex.tracker.orders.lookahead[3] == 4, name  # the default
        ex = make_executor(plan, inst, executor=name, executor_options={"reverse_margin": None})
        assert ex.tracker.orders.lookahead[3] == -1, name


def _reversed(plan, inst, unc, margin):
    ex = make_executor(
        plan, inst, uncertainty=unc, seed=0, executor="btpg",
        executor_options={"reverse_margin": margin},
    )  # fmt: skip
    while not ex.step():
        pass
    assert ex.status == "completed" and ex.world.contacts == 0
    return int((ex.pair_state == PairState.REVERSED).sum()), ex.finish_times


def test_a_larger_margin_takes_fewer_passes_against_the_plan(smart_plan):
    """Under delays: fewer reversed passes as the margin grows; none when it is huge, and
    then the run is the ``adg``'s bit for bit (forward claims delay nobody)."""
    plan, inst = smart_plan(PLAN)
    unc = RandomDelay(0.05, 5.0)
    counts = [_reversed(plan, inst, unc, m)[0] for m in (None, 4)]
    never, finish = _reversed(plan, inst, unc, 10**6)
    assert counts[0] > counts[1] > never == 0  # 2, 1, 0 on this plan and seed
    adg = execute(plan, inst, uncertainty=unc, seed=0)
    assert np.array_equal(finish, adg.finish_times)
