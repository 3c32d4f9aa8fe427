"""The executor registry and the btpg / stpg executors on every model and uncertainty."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.execution import (
    BTPGExecutor,
    Executor,
    STPGExecutor,
    available_executors,
    execute,
    get_executor,
    make_executor,
)
from mapf_gym.maps import GridMap, random_instance
from mapf_gym.planners import get
from mapf_gym.sim import CommunicationLatency, RandomDelay, SpeedNoise

EXECUTORS = ("adg", "btpg", "stpg")


def test_registry_names_and_errors():
    assert available_executors() == sorted([*EXECUTORS, "claim"])  # claim: test_claims.py
    assert get_executor("btpg") is BTPGExecutor and get_executor("stpg") is STPGExecutor
    with pytest.raises(ConfigError, match="unknown executor 'nope'; available: adg, btpg"):
        get_executor("nope")


@pytest.fixture(scope="module")
def instance():
    grid = GridMap.from_ascii("\n".join(["........"] * 8))
    return random_instance(grid, 10, np.random.default_rng(3))


@pytest.fixture(scope="module")
def plans(instance):
    out = {}
    for model in ("standard", "rotation", "kinodynamic"):
        res = get("pp-restarts").solve(instance, model=model, time_limit=20.0, seed=0)
        assert res.status == "solved"
        out[model] = res.plan
    return out


def test_bad_options_are_refused(plans, instance):
    with pytest.raises(ConfigError, match="lookahead"):
        make_executor(
            plans["standard"], instance, executor="btpg", executor_options={"lookahead": -1}
        )
    with pytest.raises(ConfigError, match="period"):
        make_executor(plans["standard"], instance, executor="stpg", executor_options={"period": 0})


@pytest.mark.parametrize("model", ["standard", "rotation", "kinodynamic"])
@pytest.mark.parametrize("name", EXECUTORS)
def test_every_model_every_uncertainty(plans, instance, model, name):
    """Delays, speed noise and jittery communication latency: completed, no contact."""
    unc = RandomDelay(0.05, 5.0) + SpeedNoise(0.2) + CommunicationLatency(0.3, 0.2)
    res = execute(plans[model], instance, uncertainty=unc, seed=1, executor=name)
    assert res.status == "completed", res.message
    assert res.contacts == 0 and res.min_separation >= 0.35


@pytest.mark.parametrize("name", EXECUTORS)
def test_same_seed_same_execution(plans, instance, name):
    unc = RandomDelay(0.05, 5.0) + CommunicationLatency(0.2, 0.1)
    a = execute(plans["standard"], instance, uncertainty=unc, seed=4, executor=name)
    b = execute(plans["standard"], instance, uncertainty=unc, seed=4, executor=name)
    assert a.finish_times.tobytes() == b.finish_times.tobytes() and a.steps == b.steps
    ex = make_executor(plans["standard"], instance, uncertainty=unc, seed=4, executor=name)
    assert isinstance(ex, Executor)
    while not ex.step():
        pass
    ex.reset(seed=4)  # a reset reproduces the run, claims and flips included
    while not ex.step():
        pass
    assert ex.finish_times.tobytes() == a.finish_times.tobytes()


def test_stpg_reoptimises_under_delays_and_never_without(plans, instance):
    plan = plans["standard"]
    plain = execute(plan, instance, seed=0)
    ex = make_executor(plan, instance, seed=0, executor="stpg")
    while not ex.step():
        pass
    assert ex.num_rounds == 0 and np.mean(ex.finish_times) <= plain.aet + 1e-9
    for search in ("search", "greedy"):
        unc = RandomDelay(0.1, 5.0)
        opts = {"search": search, "period": 2.0}
        ex = make_executor(
            plan, instance, uncertainty=unc, seed=2, executor="stpg", executor_options=opts
        )
        while not ex.step():
            pass
        assert ex.status == "completed" and ex.num_rounds > 0
        if search == "greedy":
            assert ex.num_nodes == 0  # the greedy pass runs no search


def test_stop_clocks_kernel_equals_the_array_expression():
    """The compiled delay detection matches the array operations it replaced."""
    from mapf_gym.execution.stpg_kernels import observe_stops

    rng = np.random.default_rng(3)
    n, dt, detect, rest = 200, 0.1, 1.0, 0.01
    stopped = np.where(rng.random(n) < 0.5, rng.choice([0.85, 0.9, 0.95, 1.2], n), 0.0)
    for _ in range(20):
        v = np.where(rng.random(n) < 0.7, 0.0, rng.normal(0, 0.05, n))
        w = np.where(rng.random(n) < 0.8, 0.0, rng.normal(0, 0.01, n))
        finished, held = rng.random(n) < 0.1, rng.random(n) < 0.1
        cur, known = rng.integers(0, 5, n), rng.integers(0, 5, n)
        busy = ~finished & (cur < known) & ~held
        still = (np.abs(v) <= rest) & (np.abs(w) < 1e-3)
        expect = np.where(busy & still, stopped + dt, 0.0)
        seen = bool(np.any((expect >= detect) & (stopped < detect)))
        got = stopped.copy()
        assert observe_stops(v, w, rest, finished, cur, known, held, got, dt, detect) == seen
        assert got.tobytes() == expect.tobytes()
        stopped = expect


def test_stpg_options_are_checked(plans, instance):
    bads = (({"search": "nope"}, "search must be one of"), ({"hold": -1}, "hold"))
    for bad, match in (*bads, ({"structure": "nope"}, "structure must be one of")):
        with pytest.raises(ConfigError, match=match):
            make_executor(plans["standard"], instance, executor="stpg", executor_options=bad)
    ex = make_executor(
        plans["standard"], instance, executor="stpg", executor_options={"hold": None}
    )
    assert ex.tracker.orders.lookahead[2] == -1
    assert ex.tracker.orders.structure == "consecutive"  # the default


@pytest.mark.parametrize("model", ["standard", "kinodynamic"])
def test_stpg_on_the_isolated_structure(plans, instance, model):
    """``structure="isolated"`` (btpg's pairs): safe under delays and latency, and it switches."""
    unc = RandomDelay(0.1, 5.0) + CommunicationLatency(0.3, 0.2)
    opts = {"structure": "isolated", "period": 2.0}
    ex = make_executor(
        plans[model], instance, uncertainty=unc, seed=2, executor="stpg", executor_options=opts
    )
    fine = make_executor(plans[model], instance, executor="stpg").tracker.orders
    assert ex.tracker.orders.structure == "isolated"
    assert ex.tracker.orders.num_pairs < fine.num_pairs
    while not ex.step():
        pass
    assert ex.status == "completed" and ex.num_rounds > 0 and ex.world.contacts == 0


def test_btpg_claims_and_exposes_pair_states(plans, instance):
    ex = make_executor(plans["standard"], instance, seed=0, executor="btpg")
    assert (ex.pair_state == 2).any()  # open pairs before anyone moves
    while not ex.step():
        pass
    assert ex.status == "completed" and not (ex.pair_state == 2).any()


def test_cli_execute_executor_option(tmp_path, plans, instance, capsys):
    from mapf_gym.cli import main
    from mapf_gym.maps.movingai import write_map, write_scen
    from mapf_gym.plan import write_plan

    write_map(instance.grid, tmp_path / "m.map")
    write_scen(instance, tmp_path / "m.scen", map_file="m.map")
    write_plan(plans["standard"], tmp_path / "p.json")
    argv = ["execute", "--map", str(tmp_path / "m.map"), "--scen", str(tmp_path / "m.scen")]
    argv += ["--plan", str(tmp_path / "p.json"), "--executor", "btpg", "--json"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "completed"
    assert main([*argv[:-3], "--executor", "nope"]) == 2
    assert "--executor: unknown executor 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["btpg", "stpg"])
def test_testbed_profile(plans, instance, name):
    """The testbed profile (release polling, at-rest confirmation) with switching orders."""
    unc = RandomDelay(0.05, 5.0) + CommunicationLatency(0.3, 0.2)
    res = execute(
        plans["standard"], instance, uncertainty=unc, seed=1, executor=name, profile="testbed"
    )
    assert res.status == "completed", res.message
    assert res.contacts == 0


@pytest.mark.parametrize("name", ["btpg", "stpg"])
def test_env_takes_the_executor_by_name(name):
    """The PettingZoo env builds its executor through ``make_executor(executor=...)``."""
    from mapf_gym.envs import parallel_env

    grid = GridMap.from_ascii("\n".join(["........"] * 8))
    env = parallel_env(
        map=grid, num_robots=6, uncertainty=RandomDelay(0.05, 5.0), decision_steps=10,
        executor_options={"executor": name},
    )  # fmt: skip
    env.reset(seed=0)
    for i, agent in enumerate(env.agents):
        env.action_space(agent).seed(i)
    while env.agents:
        env.step({a: env.action_space(a).sample() for a in env.agents})
    executor = env.unwrapped.core.executor
    assert type(executor) is get_executor(name) and executor.status == "completed"
