"""Env speed: agent-steps per second of the parallel env, next to the bare executor.

For 10, 100 and 1000 robots on the warehouse map (the smart plans of
``../shared/smart-plans`` for 100 and 1000; PP plans 10), the parallel env steps with
random actions, once in ``hold`` mode (random hold masks) and once in ``velocity`` mode
(random commands). The bare executor then runs the same plan with exactly the same inputs
(``step_unchecked(None, hold)`` / ``drive(v, w)``) in the same process, so the ratio is the
env's overhead: action dicts in, observations, rewards and dicts out. Env and executor runs
alternate ``--rounds`` times, each replaying the same seeded episode, timed in chunks of
``CHUNK`` consecutive steps (CPU time by default, so time the process spends descheduled
does not count): a chunk's time is its fastest over the rounds (the least disturbed by other
processes sharing the caches), and the time per step is the sum of those over the steps.
Each run starts after a full garbage collection, so the setup's garbage is not collected
inside the timed steps (the collections the steps themselves cause are timed).

``--envs joint`` (or ``parallel joint``) measures the Gymnasium joint env
(:class:`~mapf_gym.envs.MAPFExecEnv`) the same way: the same episodes with one action array
in and one observation array out, so it shows what the PettingZoo per-agent dicts cost.

Targets (issue 9): >= 250k agent-steps/s at 100 robots on one core; env per-step time
within 2x the bare executor's at 100 and 1000 robots.

    python benchmarks/env_speed.py --robots 10 100 1000 --steps 300 --envs parallel joint
"""

from __future__ import annotations

import argparse
import gc
import itertools
import time
import warnings
from pathlib import Path

import numpy as np

from mapf_gym.envs import MAPFExecEnv, MAPFExecParallelEnv, RandomPolicy
from mapf_gym.execution import make_executor

SHARED = Path(__file__).resolve().parents[2] / "shared"
PLAN = "warehouse-10-20-10-2-1-random-1-{n}.paths.txt"
CHUNK = 10  # steps timed together (a CPU-clock read costs ~5 us here)


ENVS = {"parallel": MAPFExecParallelEnv, "joint": MAPFExecEnv}


def make_env(n: int, mode: str, kind: str = "parallel") -> tuple:
    """The env (``kind``: a key of :data:`ENVS`) and its reset options for ``n`` robots.

    A smart plan is used when there is one.
    """
    plan = SHARED / "smart-plans" / PLAN.format(n=n)
    kw, options = {}, {}
    if plan.exists() and n > 10:
        kw = {"scen": "random-1", "data_dir": str(SHARED / "movingai")}
        options = {"plan": str(plan)}
    return ENVS[kind](map="warehouse", num_robots=n, action_mode=mode, **kw), options


def _actions(env, obs, steps: int) -> list:
    """``steps`` seeded random actions: dicts for the parallel env, arrays for the joint one."""
    if isinstance(env, MAPFExecEnv):
        env.action_space.seed(0)
        return [env.action_space.sample() for _ in range(steps)]
    policy = RandomPolicy(env, seed=0)
    return [policy(obs) for _ in range(steps)]


def _time_env(env, options: dict, actions: list[dict], clock) -> list[float]:
    """Seconds of each chunk of env steps over one episode of ``actions`` (a seeded reset)."""
    env.reset(seed=0, options=options)
    gc.collect()  # setup garbage: a full collection here takes ~0.1 s
    marks = [clock()]
    joint = isinstance(env, MAPFExecEnv)
    for i, act in enumerate(actions, 1):
        out = env.step(act)  # joint: (obs, reward, terminated, truncated, info)
        if (out[2] or out[3]) if joint else not env.agents:
            break
        if i % CHUNK == 0:
            marks.append(clock())
    marks.append(clock())
    return np.diff(marks).tolist()


def _exec_inputs(env, actions: list[dict], mode: str) -> list:
    """The bare executor's inputs equal to the env's ``actions``."""
    r = env.unwrapped.core.robot
    if isinstance(env, MAPFExecEnv):
        if mode == "hold":
            return [np.asarray(a, dtype=bool) for a in actions]
        arr = [np.asarray(a, dtype=np.float64) for a in actions]
    else:
        agents = env.possible_agents
        if mode == "hold":
            return [np.array([a[k] for k in agents], dtype=bool) for a in actions]
        arr = [np.stack([a[k] for k in agents]).astype(np.float64) for a in actions]
    return [(np.clip(x[:, 0], 0, 1) * r.max_speed, x[:, 1] * r.max_angular_speed) for x in arr]


def _time_exec(core, inputs: list, mode: str, clock) -> list[float]:
    """Seconds of each chunk of steps of a fresh bare executor on the same plan and inputs."""
    ex = make_executor(core.plan, core.instance, seed=core.episode_seed)
    gc.collect()
    marks = [clock()]
    for i, x in enumerate(inputs, 1):
        if ex.step_unchecked(None, x) if mode == "hold" else ex.drive(*x):
            break
        if i % CHUNK == 0:
            marks.append(clock())
    marks.append(clock())
    return np.diff(marks).tolist()


def bench(n: int, mode: str, steps: int, clock, rounds: int = 5, kind: str = "parallel") -> dict:
    """Milliseconds per step of the env and of the bare executor on the same inputs.

    Alternates ``rounds`` env and executor runs of the same episode; each chunk of
    ``CHUNK`` steps counts with its fastest time over the rounds.
    """
    env, options = make_env(n, mode, kind)
    obs, _ = env.reset(seed=0, options=options)
    actions = _actions(env, obs, steps)
    env_s, exec_s = [], []
    done = steps
    for _ in range(rounds):
        env_s.append(_time_env(env, options, actions, clock))
        core = env.unwrapped.core
        done = core.executor.steps  # the episode may end before ``steps``
        exec_s.append(_time_exec(core, _exec_inputs(env, actions[:done], mode), mode, clock))
    env_ms = np.min(env_s, axis=0).sum() / done * 1e3  # same episode each round: same chunks
    exec_ms = np.min(exec_s, axis=0).sum() / done * 1e3
    return {"env": kind, "robots": n, "mode": mode, "env_ms": env_ms, "exec_ms": exec_ms}


def main(argv: list[str] | None = None) -> list[dict]:
    """Print one line per robot count and mode; return the rows."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 100, 1000])
    parser.add_argument("--steps", type=int, default=300, help="env steps per measurement")
    parser.add_argument("--clock", choices=["wall", "cpu"], default="cpu")
    parser.add_argument("--rounds", type=int, default=5, help="runs each; per chunk the fastest")
    parser.add_argument("--envs", nargs="+", choices=sorted(ENVS), default=["parallel"])
    args = parser.parse_args(argv)
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    rows = []
    head = ("env", "robots", "mode", "env ms", "exec ms", "ratio", "agent-steps/s")
    print("{:<8} {:>6} {:<9} {:>8} {:>8} {:>6} {:>14}".format(*head))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for kind, n, mode in itertools.product(args.envs, args.robots, ("hold", "velocity")):
            row = bench(n, mode, args.steps, clock, args.rounds, kind)
            row["ratio"] = row["env_ms"] / row["exec_ms"]
            row["agent_steps_per_s"] = n / (row["env_ms"] / 1e3)
            rows.append(row)
            print(
                f"{kind:<8} {n:>6} {mode:<9} {row['env_ms']:>8.3f} {row['exec_ms']:>8.3f} "
                f"{row['ratio']:>6.2f} {row['agent_steps_per_s']:>14,.0f}"
            )
    return rows


if __name__ == "__main__":
    main()
