"""Planner benchmark: runtime and sum of costs for the first k agents of ``<map>-random-1.scen``.

For each planner, model and map, runs k = step, 2 step, ... agents until the planner fails to
solve within the time limit (or ``--max-agents``), printing one line per run and a summary with
the largest k solved next to the reference figures of public C++ implementations (60 s limit,
standard model; listed in ``REFERENCE`` below and in the README). Anytime planners (``lns``,
``pp-restarts``, ``lacam``) report the time of their first plan and the sum of costs at the
time limit; ``--first`` stops them at their first plan (time to first plan only, fast sweeps).
``--baseline pp`` also runs that planner on each instance and prints the runtime and SoC
ratios against it (the machine is shared, so ratios measured in the same run are the figures
to compare, not absolute times). ``--option key=value`` passes planner options (e.g. CBS's
reasoning switches ``target=false``); ``--markdown`` ends with the summary as a Markdown
table (largest k, time to the first plan, SoC at the limit against the lower bound, and the
C++ reference), the table of the README's "Planner benchmark".

Examples::

    python benchmarks/planners.py                       # quick: pp + pbs (+ cbs, lns), 5 s
    python benchmarks/planners.py --planners pbs --maps random-64-64-10 warehouse-10-20-10-2-1 \\
        --time-limit 60 --start 400
    python benchmarks/planners.py --planners pbs --models rotation --k 1 --time-limit 10
    python benchmarks/planners.py --planners lacam --maps warehouse-10-20-10-2-1 --start 1000 \\
        --first --baseline pp --time-limit 60
    python benchmarks/planners.py --planners lns --models kinodynamic --k 0.5 --start 100
    python benchmarks/planners.py --planners cbs --option rectangle=false --start 120 --markdown
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from mapf_gym.maps import load_instance
from mapf_gym.planners import available, get

ROOT = Path(__file__).resolve().parents[1]
#: Agent-count steps per planner (the contract: 50 for PBS and PP, 10 for CBS).
STEPS = {"pbs": 50, "pp": 50, "pp-restarts": 50, "cbs": 10, "lns": 50, "lacam": 100}
#: Reference (largest agents solved, runtime s) of the C++ implementations, standard model.
REFERENCE = {
    ("pbs", "random-64-64-10"): "600 agents in 43.8 s (fails at 650); 400 in 3.9 s",
    ("pbs", "warehouse-10-20-10-2-1"): "400 agents in 32 s (fails at 450); 200 in 1.4 s",
    ("cbs", "random-64-64-10"): "160 agents (0.4 s at 160)",
    ("cbs", "warehouse-10-20-10-2-1"): "130 agents (46 s)",
    ("lns", "random-64-64-10"): "400 agents: first plan 0.17 s, soc 16951 at 60 s (lb 16644)",
    ("lns", "warehouse-10-20-10-2-1"): "400 agents: first 2.3 s, soc 34932 at 60 s (lb 32827)",
}


def parse_option(text: str) -> tuple[str, object]:
    """``key=value`` with the value read as a bool, int, float or string."""
    key, sep, raw = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected key=value, got {text!r}")
    low = raw.lower()
    if low in ("true", "false"):
        return key, low == "true"
    for kind in (int, float):
        try:
            return key, kind(raw)
        except ValueError:
            pass
    return key, raw


def data_dir(arg: str | None) -> Path:
    """The movingai folder (maps/ and scens/)."""
    if arg:
        return Path(arg)
    env = os.environ.get("MAPF_GYM_SHARED")
    base = Path(env) if env else ROOT.parent / "shared"
    return base / "movingai"


class _FirstPlan(Exception):
    """Raised from the progress callback to stop an anytime planner at its first plan."""

    def __init__(self, result):
        super().__init__("first plan")
        self.result = result


def run_one(
    planner_name: str,
    inst,
    model: str,
    k: float,
    limit: float,
    seed: int,
    first_only: bool = False,
    options: dict | None = None,
) -> dict:
    """Solve one instance; for anytime planners also record the first plan's time.

    With ``first_only`` an anytime planner stops at its first plan; ``options`` go to
    ``get(planner_name, **options)``.
    """
    planner = get(planner_name, **(options or {}))
    first: list[float] = []

    def on_plan(r) -> None:
        if not first:
            first.append(r.elapsed)
        if first_only:
            raise _FirstPlan(r)

    t0 = time.perf_counter()
    try:
        res = planner.solve(inst, model=model, k=k, time_limit=limit, seed=seed, callback=on_plan)
    except _FirstPlan as stop:
        res = stop.result
    wall = time.perf_counter() - t0
    return {
        "status": res.status, "runtime": res.runtime, "wall": wall, "soc": res.soc,
        "first": first[0] if first else None, "stats": res.stats, "anytime": planner.anytime,
    }  # fmt: skip


def lower_bound(inst, model: str, k: float = 0) -> float:
    """Sum of the robots' shortest-path costs (each alone) under the model."""
    from mapf_gym.planners import get_model

    solver = get_model(model, k=k).solver(inst)
    return float(sum(solver.shortest_cost(i) for i in range(inst.num_robots)))


def baseline_line(args, r: dict, inst, model: str) -> str:
    """Run the baseline planner on the same instance; its figures and the ratios."""
    b = run_one(args.baseline, inst, model, args.k, args.time_limit, args.seed)
    if b["soc"] is None or r["soc"] is None:
        return f"baseline {args.baseline}: {b['status']} in {b['runtime']:.2f} s"
    took = r["first"] if r["first"] is not None else r["runtime"]
    return (f"baseline {args.baseline}: {b['status']} {b['runtime']:.2f} s soc {b['soc']:.0f}; "
            f"time ratio {took / max(b['runtime'], 1e-9):.2f}, soc ratio "
            f"{r['soc'] / b['soc']:.3f}")  # fmt: skip


def sweep(args, planner: str, model: str, map_name: str, folder: Path) -> tuple[int, str, dict]:
    """Increase the agents until a failure; returns (largest solved, its summary, its figures)."""
    scen = folder / "scens" / f"{map_name}-random-1.scen"
    step = args.step or STEPS.get(planner, 50)
    n, best, summary, figures = args.start or step, 0, "-", {}
    while n <= args.max_agents:
        try:
            inst = load_instance(folder / "maps" / f"{map_name}.map", scen, n)
        except Exception as exc:  # scenario shorter than n agents
            print(f"  stop at {n} agents: {exc}")
            break
        r = run_one(planner, inst, model, args.k, args.time_limit, args.seed, args.first,
                    planner_options(args, planner))  # fmt: skip
        lb = lower_bound(inst, model, args.k)
        soc = "-" if r["soc"] is None else f"{r['soc']:.0f}"
        first = "" if r["first"] is None else f" first plan {r['first']:.2f} s"
        nodes = r["stats"].get("high_level_nodes", r["stats"].get("restarts", ""))
        print(f"  {planner:12s} {model:9s} {map_name:24s} agents {n:4d}: {r['status']:8s} "
              f"runtime {r['runtime']:6.2f} s (wall {r['wall']:6.2f}) soc {soc:>7s} "
              f"lb {lb:.0f}{first} nodes {nodes} low-level {r['stats'].get('low_level_calls')}",
              flush=True)  # fmt: skip
        if args.baseline:
            print("    " + baseline_line(args, r, inst, model), flush=True)
        if r["soc"] is None:
            break
        best = n
        summary = f"{r['runtime']:.2f} s, soc {soc} (lb {lb:.0f}){first}"
        figures = {**r, "lb": lb}
        n += step
    return best, summary, figures


def planner_options(args, planner: str) -> dict:
    """The ``--option`` values, for the planners under test (not the baseline)."""
    return dict(args.option) if planner in args.planners else {}


def markdown(args, rows: list) -> list[str]:
    """The summary as a Markdown table, one row per planner, model and map."""
    head = (f"| planner | model | map | largest k in {args.time_limit:g} s | its runtime | "
            "first plan | SoC at the limit / lb | C++ reference (60 s, standard) |")  # fmt: skip
    lines = [head, "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for planner, model, map_name, best, _, f in rows:
        plain = model == "standard" and args.k == 0
        ref = REFERENCE.get((planner, map_name), "-") if plain else "-"
        name = model if args.k == 0 else f"{model}, k = {args.k:g}"
        if not f:
            lines.append(f"| {planner} | {name} | {map_name} | none | | | | {ref} |")
            continue
        first = "-" if f["first"] is None else f"{f['first']:.2f} s"
        ratio = f"{f['soc']:.0f} / {f['lb']:.0f} ({f['soc'] / max(f['lb'], 1e-9):.3f})"
        lines.append(f"| {planner} | {name} | {map_name} | {best} | {f['runtime']:.2f} s | "
                     f"{first} | {ratio} | {ref} |")  # fmt: skip
    return lines


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints one line per run and a summary."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    known = [name for name in ("pp", "pbs", "cbs", "lns", "lacam") if name in available()]
    p.add_argument("--planners", nargs="+", default=known, help=f"default: {' '.join(known)}")
    p.add_argument("--models", nargs="+", default=["standard"], help="standard rotation ...")
    p.add_argument("--maps", nargs="+", default=["random-64-64-10"])
    p.add_argument("--k", type=float, default=0, help="k-robustness (timesteps or seconds)")
    p.add_argument("--first", action="store_true", help="stop anytime planners at a first plan")
    p.add_argument("--baseline", default=None, help="also run this planner; print ratios")
    p.add_argument("--time-limit", type=float, default=5.0, help="seconds per run (default 5)")
    p.add_argument("--start", type=int, default=None, help="first agent count (default step)")
    p.add_argument("--step", type=int, default=None, help="agent step (default per planner)")
    p.add_argument("--max-agents", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--data", default=None, help="movingai folder (default ../shared/movingai)")
    p.add_argument(
        "--option",
        action="append",
        type=parse_option,
        default=[],
        metavar="K=V",
        help="planner option (repeatable), e.g. --option target=false",
    )
    p.add_argument("--markdown", action="store_true", help="also print the summary as a table")
    args = p.parse_args(argv)
    if args.k == int(args.k):
        args.k = int(args.k)  # grid models take whole timesteps
    folder = data_dir(args.data)
    if not (folder / "maps").is_dir():
        print(f"no benchmark data in {folder}", file=sys.stderr)
        return 2
    unknown = [name for name in args.planners if name not in available()]
    if unknown:
        print(f"unknown planners {unknown}; available: {available()}", file=sys.stderr)
        return 2
    print(f"time limit {args.time_limit} s, k {args.k}, seed {args.seed}, data {folder}")
    rows = []
    for map_name in args.maps:
        for planner in args.planners:
            for model in args.models:
                best, summary, figures = sweep(args, planner, model, map_name, folder)
                rows.append((planner, model, map_name, best, summary, figures))
    print(f"\nlargest agent count solved within {args.time_limit} s:")
    for planner, model, map_name, best, summary, _ in rows:
        plain = model == "standard" and args.k == 0
        ref = REFERENCE.get((planner, map_name), "") if plain else ""
        print(f"  {planner:12s} {model:9s} {map_name:24s} {best:4d} agents ({summary})"
              + (f"  [reference 60 s: {ref}]" if ref else ""))  # fmt: skip
    if args.markdown:
        print("\n" + "\n".join(markdown(args, rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
