"""benchmarks/execution_aware.py: every objective runs, rows go to --out, a rerun resumes."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from mapf_gym.experiments import AETPredictor


@pytest.mark.slow  # about 20 s: kernels loaded and plans executed twice
def test_execution_aware_runs_every_objective_and_resumes(load_script, movingai, tmp_path, capsys):
    table = pd.DataFrame({"critical_path_mean": [10.0, 20.0, 30.0]})
    model = AETPredictor(["critical_path_mean"], degree=1).fit(table, [11.0, 21.0, 31.0])
    saved = str(model.save(tmp_path / "cp.json"))
    out = tmp_path / "rows.jsonl"
    argv = ["--maps", "random-64-64-10", "--agents", "6", "--scens", "1", "--time-limit", "0.3",
            "--delay-seeds", "0", "--predictor", saved, "--cp-predictor", saved,
            "--objectives", "aet-cp", "aet-cp-lex", "aet-cp-stall", "--data", str(movingai),
            "--out", str(out)]  # fmt: skip
    bench = load_script("benchmarks/execution_aware.py")
    assert bench.main(argv) == 0
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    names = {"soc", "aet-cp", "aet-cp-lex", "aet-cp-stall"}
    assert len(rows) == 1 and set(rows[0]["results"]) == names
    for r in rows[0]["results"].values():
        assert r["exec_bad"] == [] and r["aet"] > 0 and r["soc"] >= 6
    first = capsys.readouterr().out
    assert bench.main(argv) == 0  # resumed: nothing planned again, the same summary
    assert out.read_text().count("\n") == 1
    table_lines = [x for x in first.splitlines() if x.startswith("| random")]
    second = capsys.readouterr().out
    assert len(table_lines) == 3 and all(x in second for x in table_lines)
