"""Train an execution policy with PPO and parameter sharing, then compare it by AET.

    python examples/train_executor_sb3.py --quick          # a few minutes on 2 cores
    python examples/train_executor_sb3.py --steps 200000 --mode hold

One PPO policy acts for every robot (SuperSuit parameter sharing through
``mapf_gym.wrappers.sb3_vec_env``) on a small instance: in ``speed`` mode it chooses each
robot's speed scale, in ``hold`` mode whether to hold it. The learned policy is then run
next to ``ADGPolicy`` (the ADG executor, never slowing down) and the random policy on the
same episodes; the table reports AET and contacts, and the learning curve (evaluation AET
over training steps) is saved as a PNG. The ADG executor is the yardstick: slowing or
holding robots cannot beat it without uncertainty, so the honest target for the learned
policy is to come close to it, far ahead of random actions.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from mapf_gym.envs import ADGPolicy, MAPFExecParallelEnv, RandomPolicy
from mapf_gym.wrappers import sb3_vec_env

ENV = {"map": "empty-8-8", "num_robots": 4, "max_time": 40.0, "decision_steps": 10}


def episode(env: MAPFExecParallelEnv, act: Any, seed: int) -> dict[str, Any]:
    """Run one episode with ``act(obs_dict) -> action_dict``; its return, AET and contacts."""
    obs, _ = env.reset(seed=seed)
    total = 0.0
    while env.agents:
        obs, rew, term, trunc, infos = env.step(act(obs))
        total += sum(rew.values())
    end = next(iter(infos.values()))
    aet = end["aet"] if end["aet"] is not None else math.nan
    return {"return": total, "aet": aet, "contacts": end["contacts"], "status": end["status"]}


def ppo_policy(model: Any) -> Any:
    """The PPO model as a policy over the env's dicts (deterministic actions)."""

    def act(obs: dict[str, np.ndarray]) -> dict[str, Any]:
        agents = list(obs)
        actions, _ = model.predict(np.stack([obs[a] for a in agents]), deterministic=True)
        return dict(zip(agents, actions))

    return act


def evaluate(env: MAPFExecParallelEnv, act: Any, seeds: list[int]) -> dict[str, float]:
    """Mean return, AET (over completed episodes), contacts, completion rate."""
    rows = [episode(env, act, s) for s in seeds]
    aets = [r["aet"] for r in rows if not math.isnan(r["aet"])]
    return {
        "return": float(np.mean([r["return"] for r in rows])),
        "aet": float(np.mean(aets)) if aets else math.nan,
        "contacts": float(np.mean([r["contacts"] for r in rows])),
        "completed": len(aets) / len(rows),
    }


def train(steps: int, mode: str, chunks: int, seeds: list[int], seed: int = 0) -> tuple:
    """PPO for ``steps`` steps in ``chunks``; the model and the curve (steps, eval return)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(1)
    set_random_seed(seed)  # PPO(seed=) would call VecEnv.seed, which SuperSuit lacks
    kwargs = {**ENV, "action_mode": mode}
    venv = sb3_vec_env(2, **kwargs)
    model = PPO(
        "MlpPolicy", venv, n_steps=64, batch_size=128, learning_rate=3e-3, gamma=0.99,
        verbose=0, device="cpu",
    )  # fmt: skip
    model.set_logger(Logger(None, []))  # verbose=0 alone still makes an empty SB3-* temp dir
    env = MAPFExecParallelEnv(**kwargs)
    curve = [(0, evaluate(env, ppo_policy(model), seeds)["return"])]
    for k in range(chunks):
        model.learn(steps // chunks, reset_num_timesteps=k == 0)
        curve.append((model.num_timesteps, evaluate(env, ppo_policy(model), seeds)["return"]))
    venv.close()
    return model, curve


def save_curve(curve: list[tuple[int, float]], path: Path) -> Path:
    """The learning curve (evaluation return over training steps) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot([c[0] for c in curve], [c[1] for c in curve], marker="o")
    ax.set_xlabel("training steps (robot-decisions)")
    ax.set_ylabel("evaluation return (= -AET x robots)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Train, evaluate against ADGPolicy and random, print the table; return the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a short run (a few minutes)")
    parser.add_argument("--steps", type=int, default=100_000, help="PPO steps")
    parser.add_argument("--mode", choices=["speed", "hold"], default="speed")
    parser.add_argument("--episodes", type=int, default=5, help="evaluation episodes")
    parser.add_argument("--out", default="train_executor_curve.png", help="learning-curve PNG")
    args = parser.parse_args(argv)
    steps, chunks = (8192, 4) if args.quick else (args.steps, 10)
    seeds = list(range(1000, 1000 + args.episodes))
    started = time.perf_counter()
    model, curve = train(steps, args.mode, chunks, seeds)
    env = MAPFExecParallelEnv(**ENV, action_mode=args.mode)
    table = {
        "PPO (learned)": evaluate(env, ppo_policy(model), seeds),
        "ADGPolicy": evaluate(env, ADGPolicy(env), seeds),
        "random": evaluate(env, RandomPolicy(env, seed=0), seeds),
    }
    print(f"{'policy':<15} {'AET s':>8} {'return':>9} {'contacts':>9} {'completed':>10}")
    for name, row in table.items():
        print(
            f"{name:<15} {row['aet']:>8.2f} {row['return']:>9.1f} {row['contacts']:>9.1f} "
            f"{row['completed']:>10.0%}"
        )
    png = save_curve(curve, Path(args.out))
    print(f"learning curve: {png}  ({time.perf_counter() - started:.0f} s)")
    return {"table": table, "curve": curve, "png": png}


if __name__ == "__main__":
    main()
