"""AET of the ``adg``, ``btpg`` and ``stpg`` executors side by side, and their step cost.

For each map, robot count, uncertainty condition and seed, the same third-party plan
(``../shared/smart-plans``; 400 robots = the first 400 of the 500-robot plan, a valid plan
too) is executed by every executor with the same delay seed. Conditions: ``RandomDelay`` at
each ``--rates`` value (per second, ``--duration`` s stops), and the heaviest rate plus
``CommunicationLatency(--latency, jitter = latency / 2)``. Printed: mean AET per executor
and the change of ``btpg`` / ``stpg`` against ``adg`` in the same run (negative = faster),
and of ``stpg`` against ``btpg``.
Then the wall time per control step at ``--step-robots`` robots (warehouse), each
executor against ``adg`` measured in the same run, after building its graph; also the
process CPU time per step (less sensitive than the wall time to other jobs on the machine).
The executors take turns, ``--steps / --chunks`` steps each, so that a change of the
machine's load during the run disturbs all of them alike.

Bounded by default (100 robots, 2 seeds, two rates): a few minutes on 2 cores. The issue's
full grid is ``--robots 100 400 --seeds 5 --rates 0.005 0.02 0.05``. On a shared machine the
wall-time figures are noisy; the ratios are measured in the same run. With ``--out FILE``
each run is appended to FILE (JSON lines) as it ends and runs already there are reused,
so a long grid can be stopped and resumed (the table is printed from the file's runs).

``--executors`` picks the columns (default ``adg btpg stpg``; ``adg`` always runs, it is the
baseline): any registered name, or a variant of :data:`VARIANTS` such as ``stpg-isolated``
(``stpg`` on ``btpg``'s structure, pairs one fixed visit apart, rounds at most every 2 s:
its defaults before). Each column is the change of mean AET against ``adg``; with
``btpg`` among them, the last column is the last executor against ``btpg``.
``--delay-share`` adds, per column, the share of ``adg``'s delay-induced time it avoids
(an executor's delay-induced time is its mean AET minus its AET without uncertainty, one
more run per plan and executor), which is how the switchable-TPG papers report their gains.

Usage::

    python benchmarks/executors.py [--maps warehouse random room] [--robots 100 400]
        [--out runs.jsonl] [--skip-aet | --skip-steps]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from mapf_gym.adg import build_adg, passing_orders
from mapf_gym.execution import execute, make_executor
from mapf_gym.maps import load_instance
from mapf_gym.plan import Plan, read_plan
from mapf_gym.sim import CommunicationLatency, RandomDelay

SHARED = Path(__file__).resolve().parents[2] / "shared"
MAPS = {"warehouse": "warehouse-10-20-10-2-1", "random": "random-64-64-10", "room": "room-64-64-16"}
EXECUTORS = ("adg", "btpg", "stpg")
#: Benchmark columns that are a registered executor with options: name -> (executor, options).
VARIANTS = {"stpg-isolated": ("stpg", {"structure": "isolated", "min_interval": 2.0})}


def executor_of(column: str) -> tuple[str, dict]:
    """(registered executor name, executor options) of a benchmark column."""
    name, options = VARIANTS.get(column, (column, {}))
    return name, dict(options)


def load(map_name: str, robots: int) -> tuple[Plan, object]:
    """(plan, instance): the first ``robots`` robots of the smallest shared plan with as many."""
    sizes = sorted(
        int(p.name.rsplit("-", 1)[1].split(".")[0])
        for p in (SHARED / "smart-plans").glob(f"{map_name}-random-1-*.paths.txt")
    )
    size = next(s for s in sizes if s >= robots)
    plan = read_plan(SHARED / "smart-plans" / f"{map_name}-random-1-{size}.paths.txt")
    plan = Plan(plan.paths[:robots], model=plan.model)
    mv = SHARED / "movingai"
    scen = mv / "scens" / f"{map_name}-random-1.scen"
    return plan, load_instance(mv / "maps" / f"{map_name}.map", scen, robots)


def conditions(args: argparse.Namespace) -> list[tuple[str, object]]:
    """(label, uncertainty model) pairs."""
    out = [(f"delay {r:g}/s", RandomDelay(r, args.duration)) for r in args.rates]
    heavy = max(args.rates)
    lat = CommunicationLatency(args.latency, args.latency / 2)
    label = f"delay {heavy:g}/s + latency {args.latency:g} s"
    out.append((label, RandomDelay(heavy, args.duration) + lat))
    return [(k, u) for k, u in out if args.match is None or args.match in k]


def run_key(short: str, robots: int, label: str, seed: int, executor: str) -> str:
    """The key of one run in the ``--out`` file."""
    return f"{short}|{robots}|{label}|{seed}|{executor}"


def load_runs(path: Path | None) -> dict[str, dict]:
    """The runs recorded so far in ``path`` (JSON lines), by :func:`run_key`."""
    if path is None or not path.exists():
        return {}
    runs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {r["key"]: r for r in runs}


def run_once(plan: Plan, inst: object, unc: object, k: str, seed: int, column: str, done, args):
    """One execution (or the recorded one): ``{"aet", "contacts", ...}``; appended to --out."""
    if k not in done:
        begin = time.perf_counter()
        name, options = executor_of(column)
        res = execute(
            plan, inst, uncertainty=unc, seed=seed, executor=name, executor_options=options
        )
        if res.status != "completed":
            raise SystemExit(f"{k}: {res.status}: {res.message}")
        done[k] = dict(key=k, aet=res.aet, contacts=int(res.contacts))
        done[k]["wall_s"] = round(time.perf_counter() - begin, 1)
        if args.out is not None:
            with args.out.open("a") as f:
                f.write(json.dumps(done[k]) + "\n")
    return done[k]


def aet_row(plan: Plan, inst: object, unc: object, key: tuple, args: argparse.Namespace):
    """Mean adg AET (s); each column's change against it (%); contacts; mean AETs (s).

    Each run is appended to ``args.out`` as soon as it ends; runs found there are reused.
    """
    done = load_runs(args.out)
    aet: dict[str, list[float]] = {e: [] for e in args.executors}
    contacts = 0
    for seed in range(args.seeds):
        for e in args.executors:
            run = run_once(plan, inst, unc, run_key(*key, seed, e), seed, e, done, args)
            aet[e].append(run["aet"])
            contacts += run["contacts"]
    mean = {e: float(np.mean(v)) for e, v in aet.items()}
    base = mean["adg"]
    rel = [100.0 * (mean[e] / base - 1.0) for e in args.executors[1:]]
    if "btpg" in args.executors and args.executors[-1] != "btpg":
        rel.append(100.0 * (mean[args.executors[-1]] / mean["btpg"] - 1.0))
    return base, rel, contacts, mean


def delay_share(plan: Plan, inst: object, short: str, robots: int, mean: dict, args) -> list:
    """Share (%) of adg's delay-induced time each column avoids.

    The delay-induced time of an executor is its mean AET minus its AET without
    uncertainty (one more run per plan and executor); a column's share is how much
    smaller its delay-induced time is than adg's, as a percentage of adg's.
    """
    done = load_runs(args.out)
    calm = {
        e: run_once(plan, inst, None, run_key(short, robots, "none", 0, e), 0, e, done, args)["aet"]
        for e in args.executors
    }
    induced = {e: mean[e] - calm[e] for e in args.executors}
    base = induced["adg"]
    return [100.0 * (base - induced[e]) / base for e in args.executors[1:]]


def aet_table(args: argparse.Namespace) -> None:
    """Print mean AET per executor and the change against adg, as a Markdown table."""
    cols = list(args.executors[1:])
    head = ["map", "robots", "condition", "seeds", "adg AET (s)", *cols]
    if "btpg" in args.executors and args.executors[-1] != "btpg":
        head.append(f"{args.executors[-1]} vs btpg")
    if args.delay_share:
        head += [f"{c}: delay time avoided" for c in cols]
    print("| " + " | ".join((*head, "contacts")) + " |")
    print("| --- " * (len(head) + 1) + "|")
    for robots in args.robots:
        for short in args.maps:
            plan, inst = load(MAPS[short], robots)
            for label, unc in conditions(args):
                base, rel, contacts, mean = aet_row(plan, inst, unc, (short, robots, label), args)
                if args.delay_share:
                    rel += delay_share(plan, inst, short, robots, mean, args)
                cells = " | ".join(f"{x:+.2f} %" for x in rel)
                print(
                    f"| {short} | {robots} | {label} | {args.seeds} | {base:.1f} | {cells} | "
                    f"{contacts} |",
                    flush=True,
                )


def step_cost(args: argparse.Namespace) -> None:
    """Wall time per control step of each executor, against adg in the same run."""
    plan, inst = load(MAPS["warehouse"], args.step_robots)
    start = time.perf_counter()
    adg = build_adg(plan, inst)
    built = time.perf_counter()
    orders = passing_orders(adg)
    marked = time.perf_counter()
    fine = passing_orders(adg, structure="consecutive") if "stpg" in args.executors else None
    fine_s = time.perf_counter() - marked
    print(
        f"{args.step_robots} robots: ADG build {built - start:.2f} s; passing orders and BTPG "
        f"marking {marked - built:.2f} s ({orders.num_pairs} pairs, "
        f"{int(orders.bidirectional.sum())} bidirectional)"
    )
    if fine is not None:
        print(
            f"  consecutive structure {fine_s:.2f} s ({fine.num_pairs} pairs, "
            f"{int(fine.bidirectional.sum())} bidirectional)"
        )
    unc = RandomDelay(max(args.rates), args.duration)
    runs = {}
    for e in args.executors:
        name, options = executor_of(e)
        ex = make_executor(
            plan, inst, uncertainty=unc, seed=0, adg=adg, executor=name, executor_options=options
        )
        ex.warm_up()  # compile every kernel first
        for _ in range(5):
            ex.step()
        ex.reset(seed=0)
        runs[e] = ex
    times = dict.fromkeys(args.executors, 0.0)  # wall and process CPU time per step, s
    cpus = dict.fromkeys(args.executors, 0.0)
    chunk = -(-args.steps // args.chunks)
    for _ in range(args.chunks):  # executors take turns, so a change of load hits them all
        for e, ex in runs.items():
            begin, cpu = time.perf_counter(), time.process_time()
            for _ in range(chunk):
                ex.step()
            times[e] += (time.perf_counter() - begin) / (chunk * args.chunks)
            cpus[e] += (time.process_time() - cpu) / (chunk * args.chunks)
    for e in args.executors:
        print(
            f"{e}: {1e3 * times[e]:.2f} ms per control step ({times[e] / times['adg']:.2f}x adg); "
            f"CPU {1e3 * cpus[e]:.2f} ms ({cpus[e] / cpus['adg']:.2f}x)"
        )


def main() -> None:
    """Parse the options and print both tables."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", nargs="+", default=list(MAPS), choices=list(MAPS))
    ap.add_argument("--robots", nargs="+", type=int, default=[100])
    ap.add_argument("--rates", nargs="+", type=float, default=[0.02, 0.05])
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--latency", type=float, default=0.5)
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--step-robots", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument(
        "--chunks", type=int, default=10,
        help="the step-cost executors take turns over this many chunks of the steps",
    )  # fmt: skip
    ap.add_argument(
        "--executors", nargs="+", default=list(EXECUTORS),
        help="columns: registered executors or variants (stpg-isolated); adg runs first",
    )  # fmt: skip
    ap.add_argument(
        "--delay-share", action="store_true",
        help="add the share of adg's delay-induced time each column avoids",
    )  # fmt: skip
    ap.add_argument("--match", default=None, help="only the conditions whose label has this")
    ap.add_argument("--skip-aet", action="store_true", help="only the step cost")
    ap.add_argument("--skip-steps", action="store_true", help="only the AET table")
    ap.add_argument(
        "--out", type=Path, default=None,
        help="append each run to this JSON-lines file, and reuse the runs found in it",
    )  # fmt: skip
    args = ap.parse_args()
    args.executors = ["adg", *(e for e in args.executors if e != "adg")]
    print("(machine shared with other jobs: wall times are noisy, ratios are same-run)")
    if not args.skip_aet:
        aet_table(args)
    if not args.skip_steps:
        step_cost(args)


if __name__ == "__main__":
    main()
