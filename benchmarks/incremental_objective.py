"""Cost of one incremental evaluation of a critical-path objective, old path against new.

An LNS run with a critical-path AET model as its objective (``objective=predictor``,
``soc_slack=0``) is recorded: every tracker update (``{robot: RobotPath}``) and every
evaluation. The recording is then replayed, alternating, on two fresh
:class:`~mapf_gym.adg.incremental.IncrementalFeatures`:

* *old*: what the predictor's tracker did before: the paths converted by the vectorised
  :func:`~mapf_gym.adg.actions.plan_actions` and ``features()``, every tracked feature (the
  dense-pair and critical-path kernel over the whole plan at each evaluation);
* *new*: the compiled conversion and ``features(("critical_path_mean",))``, what the
  tracker of a model of ``critical_path_mean`` asks for: no pair scan, and the chains
  computed again only from the earliest planned time at which some robot's actions changed
  since the last evaluation.

Both give the same ``critical_path_mean`` at every evaluation (checked). Printed: ms per
evaluation and per update (the changed paths' conversion to actions) of each (median over
``--repeats`` replays), the ratio of their sums per evaluation, and the share of actions
whose finish was reused. Then, end to end, the LNS iterations in ``--time-limit`` s with a
tracker on the old path against the predictor's own tracker (same seed, run one after the
other, so under the same load).

Usage::

    python benchmarks/incremental_objective.py [--map warehouse-10-20-10-2-1] [--agents 200]
        [--scen 1] [--record-time 10] [--time-limit 10] [--repeats 3] [--cp-predictor FILE]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from mapf_gym.adg.incremental import IncrementalFeatures, warm_up
from mapf_gym.experiments import AETPredictor
from mapf_gym.maps import load_instance
from mapf_gym.planners import get

DATA = Path(__file__).resolve().parents[2] / "shared" / "movingai"
NAMES = ("critical_path_mean",)


class _OldFeatures(IncrementalFeatures):
    """:class:`IncrementalFeatures` converting paths by the vectorised ``plan_actions``."""

    def _convert(self, paths, robots):
        return self._convert_checked(paths, robots)


class _Recorded:
    """The predictor as an LNS objective whose tracker records every call."""

    def __init__(self, predictor: AETPredictor, full: bool = False):
        self.predictor, self.full, self.log = predictor, full, []

    def predict(self, plan, instance) -> float:
        """Whole-plan prediction (the LNS uses the tracker instead)."""
        return self.predictor.predict(plan, instance)

    def tracker(self, instance) -> _Tracker:
        """A recording tracker on ``instance``."""
        return _Tracker(self, instance)


class _Tracker:
    """Tells :class:`IncrementalFeatures` the paths; evaluates on the old or the new path."""

    def __init__(self, outer: _Recorded, instance):
        features = _OldFeatures if outer.full else IncrementalFeatures
        self.outer, self.features = outer, features(instance)

    def update(self, paths) -> None:
        """Set some robots' paths (recorded)."""
        self.outer.log.append(dict(paths))
        self.features.set_paths(paths)

    def value(self) -> float:
        """The prediction (recorded as ``None``)."""
        self.outer.log.append(None)
        feats = self.features.features(None if self.outer.full else NAMES)
        return self.outer.predictor.predict_features(feats)


def replay(log: list, instance, old: bool) -> tuple[float, float, list[float], dict]:
    """Seconds in evaluations and in updates, the values, and the tracker's stats."""
    tracked = (_OldFeatures if old else IncrementalFeatures)(instance)
    names = None if old else NAMES
    t_eval = t_update = 0.0
    values = []
    for entry in log:
        t = time.perf_counter()
        if entry is None:
            values.append(tracked.features(names)["critical_path_mean"])
            t_eval += time.perf_counter() - t
        else:
            tracked.set_paths(entry)
            t_update += time.perf_counter() - t
    return t_eval, t_update, values, tracked.stats


def main(argv: list[str] | None = None) -> int:
    """Record, replay both ways, print the figures."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--map", default="warehouse-10-20-10-2-1")
    p.add_argument("--agents", type=int, default=200)
    p.add_argument("--scen", type=int, default=1)
    p.add_argument("--record-time", type=float, default=10.0, help="s of the recorded run")
    p.add_argument("--time-limit", type=float, default=10.0, help="s per end-to-end run")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--cp-predictor", type=Path, default=None,
                   help="a saved critical-path model (default: one fitted on the fly)")  # fmt: skip
    p.add_argument("--data", type=Path, default=DATA)
    args = p.parse_args(argv)
    if not (args.data / "maps").is_dir():
        print(f"no benchmark data in {args.data}", file=sys.stderr)
        return 2
    scen = args.data / "scens" / f"{args.map}-random-{args.scen}.scen"
    inst = load_instance(args.data / "maps" / f"{args.map}.map", scen, args.agents)
    predictor = _predictor(args.cp_predictor)
    warm_up()
    rec = _Recorded(predictor)
    get("lns", objective=rec, soc_slack=0).solve(inst, time_limit=args.record_time, seed=0)
    evals = sum(e is None for e in rec.log)
    print(f"{args.map}, {args.agents} robots: {evals} evaluations, "
          f"{len(rec.log) - evals} updates recorded in {args.record_time:g} s")  # fmt: skip
    _compare(rec.log, inst, args.repeats)
    _end_to_end(predictor, inst, args.time_limit)
    return 0


def _compare(log: list, inst, repeats: int) -> None:
    """Replay ``log`` on the old and the new path, alternating; print ms and the ratio."""
    runs: dict[str, list] = {"old": [], "new": []}
    for _ in range(repeats):
        for name in runs:
            runs[name].append(replay(log, inst, old=name == "old"))
    evals = len(runs["old"][0][2])
    updates = max(len(log) - evals, 1)
    assert runs["old"][0][2] == runs["new"][0][2], "the two paths disagree"
    ms = {k: [1e3 * float(np.median([r[i] for r in v])) for i in (0, 1)] for k, v in runs.items()}
    stats = runs["new"][0][3]
    reused = stats["reused_actions"] / max(stats["actions"], 1)
    for k, (e, u) in ms.items():
        print(f"{k}: {e / evals:.2f} ms per evaluation, {u / updates:.2f} ms per update, "
              f"{(e + u) / evals:.2f} ms per evaluation with its updates")  # fmt: skip
    ratio = sum(ms["old"]) / sum(ms["new"])
    print(f"speed-up {ratio:.2f}x per evaluation with its updates (evaluation alone "
          f"{ms['old'][0] / ms['new'][0]:.2f}x, updates {ms['old'][1] / ms['new'][1]:.2f}x); "
          f"same values at all {evals} evaluations; finishes reused for {100 * reused:.0f} % "
          "of the actions")  # fmt: skip


def _end_to_end(predictor: AETPredictor, inst, time_limit: float) -> None:
    """LNS iterations in ``time_limit`` s: the tracker on the old path, then the new."""
    its = {}
    for name, objective in (("old", _Recorded(predictor, full=True)), ("new", predictor)):
        res = get("lns", objective=objective, soc_slack=0).solve(
            inst, time_limit=time_limit, seed=0
        )
        its[name] = res.stats["iterations"]
    soc = get("lns").solve(inst, time_limit=time_limit, seed=0).stats["iterations"]
    print(f"LNS iterations in {time_limit:g} s: old {its['old']}, new {its['new']} "
          f"({its['new'] / its['old']:.2f}x); objective='soc' {soc}")  # fmt: skip


def _predictor(path: Path | None) -> AETPredictor:
    """The saved critical-path model, or a linear one (slope 1 s per s) when none is given."""
    if path is not None:
        return AETPredictor.load(path)
    import pandas as pd

    table = pd.DataFrame({"critical_path_mean": [100.0, 200.0, 300.0]})
    return AETPredictor(["critical_path_mean"], degree=1).fit(table, [110.0, 210.0, 310.0])


if __name__ == "__main__":
    sys.exit(main())
