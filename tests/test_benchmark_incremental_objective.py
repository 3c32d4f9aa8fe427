"""benchmarks/incremental_objective.py: the old and new evaluation paths agree, figures print."""

from __future__ import annotations

import re


def test_incremental_objective_benchmark_replays_both_paths(load_script, movingai, capsys):
    argv = ["--map", "random-64-64-10", "--agents", "12", "--record-time", "0.5",
            "--time-limit", "0.3", "--repeats", "1", "--data", str(movingai)]  # fmt: skip
    assert load_script("benchmarks/incremental_objective.py").main(argv) == 0
    out = capsys.readouterr().out
    evals = int(re.search(r"(\d+) evaluations", out)[1])
    assert evals >= 5 and f"same values at all {evals} evaluations" in out
    assert re.search(r"speed-up [\d.]+x per evaluation", out) and "LNS iterations in 0.3 s" in out
