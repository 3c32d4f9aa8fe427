"""Execution-aware LNS: the sum of costs against predicted AET as the objective, same time.

For each map, robot count and scenario (first ``n`` robots of ``<map>-random-<s>.scen``),
MAPF-LNS runs with the same seed and time limit with ``objective="soc"`` (default) and with
``objective=predictor`` for each of two fitted :class:`~mapf_gym.experiments.AETPredictor`
(evaluated incrementally). All runs start from the same initial plan. For each final plan:
its sum of costs, its predicted AET, its measured AET from ``execute()`` without uncertainty
and the mean over ``--delay-seeds`` with ``RandomDelay(--delay-prob,
--delay-duration)``, and the LNS iterations done. The summary gives per map and robot count
the mean change of each figure (aet objective against soc, in %; negative = lower) and how
many scenarios the aet objective executed faster.

Both predictor objectives run with ``soc_slack=0`` by default (``--soc-slack``): each repair
is bounded by the neighbourhood's old sum of costs, as with ``objective="soc"``, and the
predicted AET decides among the repairs that pass (ties included). A ``-lex`` objective
(``aet-lex``, ``aet-cp-lex``) runs the same predictor with ``lexicographic=True``: a repair
that lowers the sum of costs is kept without evaluating the predictor, which only decides
among repairs of equal sum of costs. ``aet-cp-stall`` is ``aet-cp-lex`` with ``lex_stall``
(``--lex-stall``, default 2 sweeps): lexicographic until the sum of costs stalls, then the
objective alone among repairs bounded by the old sum of costs. ``--objectives`` picks them
(default ``aet aet-cp aet-cp-lex``; ``soc`` always runs, as the baseline).

``--out FILE`` appends each instance's figures to a JSON-lines file and skips the instances
already in it (same map, robots and scenario), so a stopped run resumes; the summary covers
every instance in the file.

The predictor is fitted on data disjoint from the evaluation: a bounded prelude runs the
studies' ``soc-aet`` sweep (MAPF-LNS, every yielded plan executed) on ``--fit-scens``
(default ``random-6``, ``random-7``) and their ``regression`` study, which saves
``aet_model.json`` (objective ``aet``); a linear model of ``critical_path_mean`` (the AET
with nominal action durations along the ADG's dependencies) is fitted within instances on
the same rows and saved as ``aet_critical_path.json`` (objective ``aet-cp``). Both files are
loaded back (``AETPredictor.load``); ``--predictor FILE --cp-predictor FILE`` skip the
prelude.

Bounded by default (3 maps x 100/200 robots x 5 scenarios, 3 x 10 s of planning and 12
executions per instance): 15 minutes of planning plus the executions, and the prelude (about
8 minutes; stored in ``--work``, so a second run with the same folder resumes it). At load
average 10 on 2 cores the warehouse and random maps alone took 47 minutes. Time limits are
wall-clock, so on a shared machine the objectives of an instance run one after the other
(same load), and the iteration counts are printed.

Usage::

    python benchmarks/execution_aware.py [--maps warehouse-10-20-10-2-1 ...] [--agents 100 200]
        [--scens 1 2 3 4 5] [--time-limit 10] [--predictor aet_model.json] [--work DIR]
        [--objectives aet aet-cp aet-cp-lex] [--delay-seeds 0 1 2] [--out rows.jsonl]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from mapf_gym.execution import execute
from mapf_gym.experiments import AETPredictor, ResultStore, write_report
from mapf_gym.experiments.config import from_dict
from mapf_gym.experiments.engine import sweep
from mapf_gym.maps import load_instance
from mapf_gym.planners import get
from mapf_gym.sim import RandomDelay

DATA = Path(__file__).resolve().parents[2] / "shared" / "movingai"
MAPS = ("warehouse-10-20-10-2-1", "random-64-64-10", "room-64-64-16")
#: Objective name -> (predictor name, mode): "plain" (``soc_slack``), "lex"
#: (``lexicographic=True``) or "stall" (lexicographic until the SoC stalls, ``--lex-stall``).
OBJECTIVES = {"aet": ("aet", "plain"), "aet-cp": ("aet-cp", "plain"),
              "aet-lex": ("aet", "lex"), "aet-cp-lex": ("aet-cp", "lex"),
              "aet-cp-stall": ("aet-cp", "stall")}  # fmt: skip


def fit_predictors(args: argparse.Namespace, work: Path) -> tuple[Path, Path]:
    """Fit the AET predictors on the studies' soc-aet rows; their JSON paths.

    The first is the ``regression`` study's model (all six features, quadratic, across
    instances); the second a linear model of ``critical_path_mean`` fitted within instances
    (``AETPredictor.fit(..., groups=instance)``), saved next to it.
    """
    common = {
        "maps": list(args.maps), "scenarios": list(args.fit_scens), "agents": list(args.agents),
        "planners": ["lns"], "models": ["standard"], "time_limit": args.fit_time_limit,
        "max_plans": args.fit_plans, "seeds": [args.seed],
    }  # fmt: skip
    t0 = time.perf_counter()
    soc_aet = work / "fit-soc-aet"
    sweep(from_dict({"study": "soc-aet", **common}), soc_aet, workers=1, data_dir=args.data)
    reg = work / "fit-regression"
    sweep(from_dict({"study": "regression", **common}), reg, workers=1, source=soc_aet)
    mape = write_report(reg)["mape"]["all"]  # None with fewer than two instances
    rows = ResultStore(soc_aet).load()
    rows = rows[rows["exec_status"] == "completed"]
    cp = AETPredictor(["critical_path_mean"], degree=1).fit(rows, rows["aet"], rows["instance"])
    cp_path = cp.save(reg / "aet_critical_path.json")
    print(f"predictors fitted in {time.perf_counter() - t0:.0f} s on {args.fit_scens}, "
          f"{len(rows)} executed plans of {rows['instance'].nunique()} instances (held-out "
          f"MAPE of the studies' grouped CV: {mape} %)", flush=True)  # fmt: skip
    return reg / "aet_model.json", cp_path


def measure(plan, inst, predictors: dict, args: argparse.Namespace) -> dict:
    """Predicted AET of each predictor, measured AET without and with random delays, s."""
    plain = execute(plan, inst, seed=args.seed)
    delayed = [
        execute(plan, inst, uncertainty=RandomDelay(args.delay_prob, args.delay_duration), seed=s)
        for s in args.delay_seeds
    ]
    bad = [r.status for r in [plain, *delayed] if r.status != "completed"]
    pred = {f"pred_{k}": p.predict(plan, inst) for k, p in predictors.items()}
    return pred | {"aet": plain.aet, "aet_delay": float(np.mean([r.aet for r in delayed])),
                   "exec_bad": bad}  # fmt: skip


def lns_options(name: str, predictors: dict, args: argparse.Namespace) -> dict:
    """The LNS options of objective ``name`` (``soc`` or a key of :data:`OBJECTIVES`)."""
    if name == "soc":
        return {}
    pred, mode = OBJECTIVES[name]
    if mode == "lex":
        return {"objective": predictors[pred], "lexicographic": True}
    if mode == "stall":
        return {"objective": predictors[pred], "lexicographic": True, "lex_stall": args.lex_stall}
    return {"objective": predictors[pred], "soc_slack": args.soc_slack}


def run_all(inst, predictors: dict, args: argparse.Namespace) -> dict[str, dict]:
    """LNS with each objective on one instance: the figures of each final plan."""
    out = {}
    for name in ("soc", *args.objectives):
        opts = lns_options(name, predictors, args)
        res = get("lns", **opts).solve(inst, time_limit=args.time_limit, seed=args.seed)
        if res.plan is None:
            out[name] = {"status": res.status}
            continue
        row = {"status": res.status, "soc": res.soc, "iterations": res.stats["iterations"],
               "unchanged": res.stats["unchanged"], "runtime": res.runtime,
               "switched_at": res.stats.get("switched_at")}  # fmt: skip
        out[name] = row | measure(res.plan, inst, predictors, args)
    return out


def warm_up(predictors: dict, args: argparse.Namespace) -> None:
    """Load the compiled kernels (planner, tracker, executor) before any timed run."""
    m = args.maps[0]
    inst = load_instance(args.data / "maps" / f"{m}.map",
                         args.data / "scens" / f"{m}-random-{args.scens[0]}.scen", 5)  # fmt: skip
    for name in args.objectives:
        opts = lns_options(name, predictors, args)
        res = get("lns", max_iterations=3, **opts).solve(inst, time_limit=30)
        execute(res.plan, inst)


def pct(new: float, old: float) -> float:
    """Relative change, %."""
    return 100.0 * (new - old) / old


def summary_row(m: str, n: int, name: str, pairs: list[dict], total: int) -> str:
    """One table row: objective ``name`` against ``soc`` on the instances both solved."""
    if not pairs:
        return f"| {m} | {n} | {name} | 0/{total} | | | | | | |"
    pred = f"pred_{OBJECTIVES[name][0]}"
    ch = {f: np.mean([pct(p[name][f], p["soc"][f]) for p in pairs])
          for f in ("soc", pred, "aet", "aet_delay")}  # fmt: skip
    faster = sum(p[name]["aet"] < p["soc"]["aet"] for p in pairs)
    faster_d = sum(p[name]["aet_delay"] < p["soc"]["aet_delay"] for p in pairs)
    it = [np.mean([p[o]["iterations"] for p in pairs]) for o in ("soc", name)]
    return (f"| {m} | {n} | {name} | {len(pairs)}/{total} | {ch['soc']:+.2f} % | "
            f"{ch[pred]:+.2f} % | {ch['aet']:+.2f} % | {ch['aet_delay']:+.2f} % | "
            f"{faster} / {faster_d} | {it[0]:.0f} / {it[1]:.0f} |")  # fmt: skip


def summarise(rows: list[tuple[str, int, int, dict]], names: list[str]) -> list[str]:
    """Markdown table: per map, robot count and objective, mean change against soc."""
    lines = [
        "| map | robots | objective | solved | SoC | predicted AET | AET | AET, delays "
        "| faster (AET / delays) | iterations soc / objective |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    keys = list(dict.fromkeys((m, n) for m, n, _, _ in rows))
    for m, n in keys:
        here = [r for mm, nn, _, r in rows if (mm, nn) == (m, n)]
        for name in names:
            pairs = [r for r in here if "soc" in r["soc"] and "soc" in r.get(name, {})]
            lines.append(summary_row(m, n, name, pairs, len(here)))
    return lines


def line(m: str, n: int, s: int, r: dict) -> str:
    """One instance's figures."""
    parts = [f"{m} n={n} random-{s}:"]
    for name, x in r.items():
        if "soc" not in x:
            parts.append(f"{name}: {x['status']}")
            continue
        bad = f" exec {x['exec_bad']}" if x["exec_bad"] else ""
        preds = " ".join(f"{k} {v:.2f}" for k, v in x.items() if k.startswith("pred_"))
        switch = "" if x.get("switched_at") is None else f" switched {x['switched_at']}"
        parts.append(f"{name}: soc {x['soc']:.0f} {preds} aet {x['aet']:.2f} "
                     f"delay {x['aet_delay']:.2f} it {x['iterations']}{switch}{bad}")  # fmt: skip
    return "  ".join(parts)


def parse(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--maps", nargs="+", default=list(MAPS))
    p.add_argument("--agents", nargs="+", type=int, default=[100, 200])
    p.add_argument("--scens", nargs="+", type=int, default=[1, 2, 3, 4, 5])
    p.add_argument("--time-limit", type=float, default=10.0, help="s per LNS run (default 10)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--soc-slack",
        type=float,
        default=0.0,
        help="LNS soc_slack of the predictor objectives (default 0; -1: unbounded)",
    )
    p.add_argument("--lex-stall", type=float, default=2.0,
                   help="aet-cp-stall: sweeps without a lower SoC (default 2)")  # fmt: skip
    p.add_argument("--delay-prob", type=float, default=0.02, help="random stops per second")
    p.add_argument("--delay-duration", type=float, default=3.0, help="s per stop")
    p.add_argument("--delay-seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--predictor", type=Path, default=None, help="a saved aet_model.json")
    p.add_argument("--cp-predictor", type=Path, default=None,
                   help="a saved critical-path model (aet_critical_path.json)")  # fmt: skip
    p.add_argument("--fit-scens", nargs="+", default=["random-6", "random-7"])
    p.add_argument("--fit-time-limit", type=float, default=10.0)
    p.add_argument("--fit-plans", type=int, default=8, help="plans kept per fitting run")
    p.add_argument("--work", type=Path, default=None, help="folder of the fitting prelude")
    p.add_argument("--data", type=Path, default=DATA, help="movingai folder (maps/, scens/)")
    p.add_argument("--objectives", nargs="+", choices=list(OBJECTIVES),
                   default=["aet", "aet-cp", "aet-cp-lex"], help="compared with soc")  # fmt: skip
    p.add_argument("--out", type=Path, default=None,
                   help="JSON-lines file of the figures (resumed when it exists)")  # fmt: skip
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; prints one line per instance and the summary table."""
    args = parse(argv)
    args.soc_slack = None if args.soc_slack < 0 else args.soc_slack
    if not (args.data / "maps").is_dir():
        print(f"no benchmark data in {args.data}", file=sys.stderr)
        return 2
    work = args.work or Path(tempfile.mkdtemp(prefix="execution-aware-"))
    paths = (args.predictor, args.cp_predictor)
    if None in paths:
        paths = fit_predictors(args, work)
    predictors = {name: AETPredictor.load(p) for name, p in zip(("aet", "aet-cp"), paths)}
    for name, p in zip(predictors, paths):
        print(f"objective {name}: {p} (features {predictors[name].features}, degree "
              f"{predictors[name].degree})")  # fmt: skip
    print(f"time limit {args.time_limit} s, soc_slack {args.soc_slack}, delays "
          f"{args.delay_prob}/s x {args.delay_duration} s, seeds {args.delay_seeds}",
          flush=True)  # fmt: skip
    warm_up(predictors, args)
    rows = load_rows(args.out)
    done = {(m, n, s) for m, n, s, _ in rows}
    for m in args.maps:
        for n in args.agents:
            for s in args.scens:
                if (m, n, s) in done:
                    continue
                scen = args.data / "scens" / f"{m}-random-{s}.scen"
                inst = load_instance(args.data / "maps" / f"{m}.map", scen, n)
                r = run_all(inst, predictors, args)
                rows.append((m, n, s, r))
                save_row(args.out, (m, n, s, r))
                print(line(m, n, s, r), flush=True)
    print("\nchange against objective=soc (mean over scenarios; faster: scenarios where the")
    print("objective's plan executed faster than soc's):")
    print("\n".join(summarise(rows, list(args.objectives))))
    return 0


def load_rows(path: Path | None) -> list[tuple[str, int, int, dict]]:
    """The instances already measured in the JSON-lines file ``path`` (none if absent)."""
    if path is None or not path.exists():
        return []
    rows = []
    for text in path.read_text(encoding="utf-8").splitlines():
        if text.strip():
            d = json.loads(text)
            rows.append((d["map"], int(d["robots"]), int(d["scenario"]), d["results"]))
    return rows


def save_row(path: Path | None, row: tuple[str, int, int, dict]) -> None:
    """Append one instance's figures to the JSON-lines file ``path`` (if given)."""
    if path is None:
        return
    m, n, s, r = row
    with path.open("a", encoding="utf-8") as f:
        f.write(json.dumps({"map": m, "robots": n, "scenario": s, "results": r}) + "\n")


if __name__ == "__main__":
    sys.exit(main())
