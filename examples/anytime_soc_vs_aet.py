"""Execute every improving plan of an anytime planner: does a lower SoC give a lower AET?

Runs MAPF-LNS on a random instance of a generated map, executes each improving plan it
yields on simulated robots (with random delays) and prints SoC against AET: the seed of the
SoC-vs-AET study.

    python examples/anytime_soc_vs_aet.py --map random-32-32-10 --agents 40 --time-limit 5
"""

from __future__ import annotations

import argparse

import numpy as np

from mapf_gym.execution import execute
from mapf_gym.maps import generate_map, random_instance
from mapf_gym.planners import get
from mapf_gym.sim import RandomDelay


def main(argv: list[str] | None = None) -> list[tuple[float, float, float]]:
    """Print and return ``(elapsed s, SoC, AET s)`` for every improving plan."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--map", default="random-32-32-10", help="a generator name")
    parser.add_argument("--agents", type=int, default=40)
    parser.add_argument("--time-limit", type=float, default=5.0, help="planner seconds")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    grid = generate_map(args.map, seed=args.seed)
    instance = random_instance(grid, args.agents, np.random.default_rng(args.seed))
    rows = []
    print(f"{'found at':>9} {'SoC':>7} {'AET (s)':>8}")
    planner = get("lns")
    for found in planner.iter_solutions(instance, time_limit=args.time_limit, seed=args.seed):
        run = execute(found.plan, instance, uncertainty=RandomDelay(0.02, 3.0), seed=args.seed)
        rows.append((float(found.elapsed), found.soc, run.aet))
        print(f"{found.elapsed:8.2f}s {found.soc:7.0f} {run.aet:8.2f}")
    return rows


if __name__ == "__main__":
    main()
