"""The README's Python tour and the scripts in examples/ run as documented."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_readme_python_tour_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## A tour of the Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md (tour)", "exec"), {})
    out = capsys.readouterr().out.split("\n")
    assert out[1].startswith("completed AET ")


@pytest.mark.slow
def test_anytime_example_executes_every_improvement(load_script):
    rows = load_script("examples/anytime_soc_vs_aet.py").main(
        ["--agents", "25", "--time-limit", "2"]
    )
    assert rows, "LNS yielded no plan"
    socs = [soc for _, soc, _ in rows]
    assert socs == sorted(socs, reverse=True) and len(set(socs)) == len(socs)
    assert all(aet > 0 for _, _, aet in rows)


def test_external_plan_example(load_script, movingai, smart_plans):
    row = load_script("examples/external_plan.py").main(
        [
            str(movingai / "maps" / "empty-32-32.map"),
            str(movingai / "scens" / "empty-32-32-random-1.scen"),
            str(smart_plans / "empty-32-32-random-1-20.paths.txt"),
            "--delay-prob",
            "0.02",
        ]
    )
    assert row["status"] == "completed" and row["contacts"] == 0
    assert row["soc"] == 506  # the published sum of costs of that plan


def test_planner_baselines_example_covers_every_planner_and_model(load_script):
    from mapf_gym.planners import available, available_models

    rows = load_script("examples/planner_baselines.py").main(["--quick"])
    assert len(rows) == len(available()) * len(available_models())
    done = [r for r in rows if "error" not in r]
    assert len(done) >= len(available()) * 2  # standard and rotation are everywhere
    assert all(r["status"] == "completed" and r["contacts"] == 0 for r in done)


def test_custom_planner_example_plugs_a_planner_into_the_env(load_script):
    rows = load_script("examples/custom_planner.py").main([])
    assert rows["one-at-a-time"]["status"] == rows["pp"]["status"] == "completed"
    assert rows["one-at-a-time"]["soc"] >= rows["pp"]["soc"]


@pytest.mark.slow
def test_train_executor_example_quick_improves_the_return(load_script, tmp_path):
    out = load_script("examples/train_executor_sb3.py").main(
        ["--quick", "--episodes", "3", "--out", str(tmp_path / "curve.png")]
    )
    curve = out["curve"]
    assert curve[-1][1] > curve[0][1]  # PPO's return improved over its start
    assert out["png"].stat().st_size > 0
    table = out["table"]
    assert table["ADGPolicy"]["completed"] == 1.0 and table["ADGPolicy"]["contacts"] == 0


@pytest.mark.slow
def test_train_switcher_example_quick_compares_with_every_executor(load_script):
    """The quick form, shortened: PPO and adg/btpg/stpg on unseen seeds, all safe and finite."""
    out = load_script("examples/train_switcher_sb3.py").main(
        ["--quick", "--steps", "2048", "--episodes", "2"]
    )
    table = out["table"]
    assert list(table) == ["PPO switcher", "adg", "btpg", "stpg"]
    for name, row in table.items():
        assert row["completed"] == 1.0 and row["contacts"] == 0, name
        assert 0 < row["aet"] < math.inf, name
    steps = [s for s, _ in out["curve"]]
    assert len(steps) == 3 and steps[0] == 0 < steps[1] < steps[2]  # two chunks of PPO
