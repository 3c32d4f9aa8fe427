"""Learn to switch passing orders with PPO (``order`` action mode), then compare by AET.

    python examples/train_switcher_sb3.py --quick          # a few minutes on 2 cores
    python examples/train_switcher_sb3.py --steps 200000

One PPO policy acts for every robot (SuperSuit parameter sharing through
``mapf_gym.wrappers.sb3_vec_env``) on small random instances under random delays, each
robot rewarded with the team's mean reward (``--reward team``, the default: its return
is ``-AET``) or its own (``--reward own``). In the
``order`` action mode a robot waiting to enter a location whose pass is still undecided
chooses to claim it now (1) or to yield (0, leaving it to the BTPG rule); the action mask
is part of its observation and illegal claims are no-ops, so the policy can never make
robots collide. The learned switcher is then run on unseen seeds (new instances, plans
and delays) next to the ``adg``, ``btpg`` and ``stpg`` executors on the same plans and
delay seeds; the table reports the mean AET, the contacts and the completed episodes.
Always yielding is exactly ``btpg``, so ``btpg`` is the yardstick a switcher must beat.
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any

import numpy as np

from mapf_gym.envs import MAPFExecParallelEnv
from mapf_gym.execution import execute
from mapf_gym.sim import RandomDelay
from mapf_gym.wrappers import TeamReward, sb3_vec_env

#: Small instances with heavy random delays (robots stopped about 20 % of the time).
ENV = {"map": "empty-16-16", "num_robots": 16, "decision_steps": 5, "action_mode": "order"}
DELAY = (0.05, 5.0)  # RandomDelay: starts per second and robot, seconds
EXECUTORS = ("adg", "btpg", "stpg")


def make_env() -> MAPFExecParallelEnv:
    """The order-mode env of the study (random instance per seed, random delays)."""
    return MAPFExecParallelEnv(**ENV, uncertainty=RandomDelay(*DELAY))


def run_policy(env: MAPFExecParallelEnv, act: Any, seed: int) -> dict[str, Any]:
    """One episode with ``act(obs_dict, infos) -> action_dict``: AET, contacts, status, claims."""
    obs, infos = env.reset(seed=seed)
    while env.agents:
        obs, _, _, _, infos = env.step(act(obs, infos))
    end = next(iter(infos.values()))
    aet = end["aet"] if end["aet"] is not None else math.nan
    claims = env.core.executor.num_claims
    return {"aet": aet, "contacts": end["contacts"], "status": end["status"], "claims": claims}


def run_executor(env: MAPFExecParallelEnv, name: str) -> dict[str, Any]:
    """The env's last episode (plan, instance, delay seed) run by the executor ``name``."""
    core = env.core
    res = execute(
        core.plan, core.instance, uncertainty=RandomDelay(*DELAY), seed=core.episode_seed,
        executor=name,
    )  # fmt: skip
    aet = res.aet if res.status == "completed" else math.nan
    return {"aet": aet, "contacts": res.contacts, "status": res.status, "claims": 0}


def ppo_policy(model: Any, normalise: Any) -> Any:
    """The PPO model as a policy over the env's dicts (deterministic actions)."""

    def act(obs: dict[str, np.ndarray], infos: dict) -> dict[str, Any]:
        agents = list(obs)
        x = normalise(np.stack([obs[a] for a in agents]))
        actions, _ = model.predict(x, deterministic=True)
        return dict(zip(agents, actions.tolist()))

    return act


def evaluate(model: Any, normalise: Any, seeds: list[int]) -> dict[str, dict[str, float]]:
    """Mean AET (completed episodes), contacts and completion of PPO and each executor."""
    env = make_env()
    rows: dict[str, list[dict]] = {"PPO switcher": [], **{e: [] for e in EXECUTORS}}
    for seed in seeds:
        rows["PPO switcher"].append(run_policy(env, ppo_policy(model, normalise), seed))
        for name in EXECUTORS:
            rows[name].append(run_executor(env, name))
    return {name: summarise(runs) for name, runs in rows.items()}


def summarise(runs: list[dict]) -> dict[str, float]:
    """Mean AET over completed runs, mean contacts, completed fraction, mean claims."""
    aets = [r["aet"] for r in runs if r["status"] == "completed"]
    return {
        "aet": float(np.mean(aets)) if aets else math.nan,
        "contacts": float(np.mean([r["contacts"] for r in runs])),
        "completed": len(aets) / len(runs),
        "claims": float(np.mean([r["claims"] for r in runs])),
    }


def train(steps: int, chunks: int, seeds: list[int], seed: int = 0, team: bool = True) -> tuple:
    """PPO for ``steps`` robot-decisions in ``chunks``; the model, normaliser and AET curve.

    ``team``: every robot is rewarded with the team's mean reward (:class:`TeamReward`,
    whose return is ``-AET``), else with its own (its own finish time): a claim delays
    the other robot, which only the team reward charges to the claimant.
    """
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    set_random_seed(seed)  # PPO(seed=) would call VecEnv.seed, which SuperSuit lacks
    wrapper = TeamReward if team else None
    vec = sb3_vec_env(2, wrapper=wrapper, **ENV, uncertainty=RandomDelay(*DELAY))
    venv = VecNormalize(vec, gamma=0.99)
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=256, learning_rate=1e-3, gamma=0.99,
        ent_coef=0.01, verbose=0, device="cpu",
    )  # fmt: skip
    model.set_logger(Logger(None, []))  # verbose=0 alone still makes an empty SB3-* temp dir

    def normalise(x: np.ndarray) -> np.ndarray:
        return venv.normalize_obs(x)

    def aet() -> float:
        env, act = make_env(), ppo_policy(model, normalise)
        return summarise([run_policy(env, act, s) for s in seeds])["aet"]

    curve = [(0, aet())]
    for k in range(chunks):
        model.learn(steps // chunks, reset_num_timesteps=k == 0)
        venv.training = False  # evaluation: freeze the observation statistics
        curve.append((model.num_timesteps, aet()))
        venv.training = True
    venv.close()
    return model, normalise, curve


def print_table(table: dict[str, dict[str, float]]) -> None:
    """The comparison table, with each AET's change against ``btpg``."""
    base = table["btpg"]["aet"]
    head = ("policy", "AET s", "vs btpg", "contacts", "completed", "claims")
    print(f"{head[0]:<14} {head[1]:>8} {head[2]:>8} {head[3]:>9} {head[4]:>10} {head[5]:>7}")
    for name, row in table.items():
        rel = 100.0 * (row["aet"] / base - 1.0)
        print(
            f"{name:<14} {row['aet']:>8.2f} {rel:>+7.2f}% {row['contacts']:>9.1f} "
            f"{row['completed']:>10.0%} {row['claims']:>7.1f}"
        )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Train, evaluate against adg, btpg and stpg on unseen seeds; print and return the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a few minutes)")
    parser.add_argument("--steps", type=int, default=200_000, help="PPO steps (robot-decisions)")
    parser.add_argument("--chunks", type=int, default=10, help="evaluations during training")
    parser.add_argument("--episodes", type=int, default=10, help="evaluation episodes")
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument(
        "--reward", choices=["team", "own"], default="team", help="each robot's reward"
    )
    args = parser.parse_args(argv)
    steps, chunks, episodes = args.steps, args.chunks, args.episodes
    if args.quick:
        steps, chunks, episodes = min(steps, 8192), min(chunks, 2), min(episodes, 4)
    val_seeds = list(range(100, 100 + episodes))  # learning-curve episodes
    test_seeds = list(range(10_000, 10_000 + episodes))  # unseen: never trained or tracked on
    started = time.perf_counter()
    model, normalise, curve = train(steps, chunks, val_seeds, args.seed, args.reward == "team")
    table = evaluate(model, normalise, test_seeds)
    print_table(table)
    print("learning curve (steps, PPO AET s):", ", ".join(f"({s}, {a:.2f})" for s, a in curve))
    print(f"({time.perf_counter() - started:.0f} s)")
    return {"table": table, "curve": curve}


if __name__ == "__main__":
    main()
