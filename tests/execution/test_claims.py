"""The ``claim`` executor: btpg without claims, and safe under any claims and delays."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.execution import ClaimExecutor, execute, get_executor, make_executor
from mapf_gym.sim import CommunicationLatency, RandomDelay, SpeedNoise

#: Small third-party plans of ../shared/smart-plans (see its README).
SMALL = [
    "empty-32-32-random-1-20.paths.txt",
    "random-64-64-10-random-1-20.paths.txt",
    "room-64-64-16-random-1-20.paths.txt",
    "warehouse-10-20-10-2-1-random-1-50.paths.txt",
]


def test_registered_and_without_claims_it_is_btpg_bit_for_bit(smart_plan):
    assert get_executor("claim") is ClaimExecutor
    plan, inst = smart_plan(SMALL[0])
    unc = RandomDelay(0.05, 5.0) + SpeedNoise(0.1) + CommunicationLatency(0.3, 0.2)
    for options in ({}, {"lookahead": 0}, {"reverse_margin": None}):
        kw = {"uncertainty": unc, "seed": 2, "executor_options": options}
        ref = execute(plan, inst, executor="btpg", **kw)
        got = execute(plan, inst, executor="claim", **kw)
        assert got.finish_times.tobytes() == ref.finish_times.tobytes() and got.steps == ref.steps


def test_claims_are_checked_and_counted(smart_plan):
    plan, inst = smart_plan(SMALL[0])
    ex = make_executor(plan, inst, seed=0, executor="claim", executor_options={"lookahead": 0})
    with pytest.raises(ConfigError, match="claims must have shape"):
        ex.claim(np.ones(3, dtype=bool))
    ps = ex.passes()
    assert ps.legal.any() and (ps.pair[ps.legal] >= 0).all()
    claimed = ex.claim(ps.legal)
    assert claimed.any() and not (claimed & ~ps.legal).any() and ex.num_claims == claimed.sum()
    ex.reset(seed=0)
    assert ex.num_claims == 0


@pytest.mark.slow
@pytest.mark.parametrize("name", SMALL)
def test_random_claims_under_random_delays_are_safe(smart_plan, name):
    """Random claims every step, random delays, two seeds: no contact, deadlock or stall."""
    plan, inst = smart_plan(name)
    for seed in (0, 1):
        ex = make_executor(plan, inst, uncertainty=RandomDelay(0.05, 5.0), seed=seed,
                           executor="claim")  # fmt: skip
        rng = np.random.default_rng(seed)
        while not ex.step():
            ex.claim(rng.random(ex.num_robots) < 0.5)
        where = f"{name} seed {seed}: {ex.status} {ex.message}"
        assert ex.status == "completed" and ex.num_claims > 0, where
        assert ex.world.contacts == 0 and ex.world.min_separation >= 0.35, where
        assert np.isfinite(ex.finish_times).all(), where
