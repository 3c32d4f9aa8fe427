"""CBS symmetry-reasoning benchmark: largest k solved per map/model with and without each reasoning.

For each map, model and reasoning variant, runs CBS on the first k agents of
``<map>-random-1.scen`` for k = start, start + step, ... until a run is not solved within the
time limit, and prints one line per run (wall and CPU seconds, nodes) and a summary: the
largest k solved, with the ratio to the no-reasoning baseline measured in the same run, and
the runtime ratio at the largest k both solved. Variants: ``none`` (WDG + bypass only),
``target``, ``corridor``, ``rectangle`` (each alone) and ``all`` (the default planner).

Examples::

    python benchmarks/cbs_reasoning.py                                  # quick: 10 s
    python benchmarks/cbs_reasoning.py --time-limit 60 --start 100 \\
        --maps random-64-64-10 warehouse-10-20-10-2-1 --variants none all
    python benchmarks/cbs_reasoning.py --models rotation --k 1 --start 20 --variants none all
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from planners import data_dir  # noqa: E402  (benchmarks/planners.py)

from mapf_gym.maps import load_instance  # noqa: E402
from mapf_gym.planners import get  # noqa: E402
from mapf_gym.planners.cbs import REASONING, reasoning_options  # noqa: E402

#: Planner options of each variant.
VARIANTS = {
    "none": reasoning_options(),
    **{name: reasoning_options(name) for name in REASONING},
    "all": reasoning_options(*REASONING),
}


def sweep(args, folder: Path, map_name: str, model: str, variant: str) -> dict[int, float]:
    """Runtime (s) per agent count solved, up to the first failure."""
    scen = folder / "scens" / f"{map_name}-random-1.scen"
    solved: dict[int, float] = {}
    n = args.start
    while n <= args.max_agents:
        inst = load_instance(folder / "maps" / f"{map_name}.map", scen, n)
        cpu = time.process_time()
        res = get("cbs", **VARIANTS[variant]).solve(
            inst, model=model, k=args.k, time_limit=args.time_limit
        )
        cpu = time.process_time() - cpu
        st = res.stats
        splits = " ".join(f"{x[0]}{st[f'{x}_splits'] + st[f'pair_{x}_splits']}"
                          for x in ("target", "corridor", "rectangle"))  # fmt: skip
        print(f"  {map_name:24s} {model:9s} k={args.k} {variant:9s} agents {n:4d}: "
              f"{res.status:8s} {res.runtime:6.2f} s (cpu {cpu:6.2f}) "
              f"nodes {st['high_level_nodes']} "
              f"({st['high_level_nodes'] / max(res.runtime, 1e-9):.0f}/s) "
              f"lb {st['lower_bound']} splits {splits}", flush=True)  # fmt: skip
        if res.status != "solved":
            break
        solved[n] = res.runtime
        n += args.step
    return solved


def summary(map_name: str, model: str, runs: dict[str, dict[int, float]], k: int) -> None:
    """Print the largest k per variant, its ratio to ``none``, and runtime ratios."""
    base = runs.get("none", {})
    base_best = max(base, default=0)
    for variant, solved in runs.items():
        best = max(solved, default=0)
        line = f"  {map_name:24s} {model:9s} k={k} {variant:9s} largest solved {best:4d}"
        if base and variant != "none":
            common = max(set(solved) & set(base), default=None)
            line += f"  ({best / base_best:.2f}x none's {base_best})" if base_best else ""
            if common is not None:
                line += f", runtime at {common}: {solved[common] / base[common]:.2f}x none's"
        print(line)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints one line per run and a summary."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--maps", nargs="+", default=["random-64-64-10"])
    p.add_argument("--models", nargs="+", default=["standard"], help="standard rotation")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--k", type=int, default=0, help="k-robustness")
    p.add_argument("--time-limit", type=float, default=10.0, help="seconds per run (default 10)")
    p.add_argument("--start", type=int, default=10, help="first agent count")
    p.add_argument("--step", type=int, default=10, help="agent step")
    p.add_argument("--max-agents", type=int, default=1000)
    p.add_argument("--data", default=None, help="movingai folder (default ../shared/movingai)")
    args = p.parse_args(argv)
    folder = data_dir(args.data)
    if not (folder / "maps").is_dir():
        print(f"no benchmark data in {folder}", file=sys.stderr)
        return 2
    print(f"time limit {args.time_limit} s, k {args.k}, agents {args.start} + {args.step} i")
    results = {}
    for map_name in args.maps:
        for model in args.models:
            runs = {v: sweep(args, folder, map_name, model, v) for v in args.variants}
            results[(map_name, model)] = runs
    print(f"\nlargest agent count solved within {args.time_limit} s:")
    for (map_name, model), runs in results.items():
        summary(map_name, model, runs, args.k)
    return 0


if __name__ == "__main__":
    sys.exit(main())
