"""The README's Python tour and the scripts in examples/ run as documented."""

from __future__ import annotations

import importlib.util
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "examples" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_python_tour_runs(capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("## A tour of the Python API", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    exec(compile(code, "README.md (tour)", "exec"), {})
    out = capsys.readouterr().out.split("\n")
    assert out[1].startswith("completed AET ")


@pytest.mark.slow
def test_anytime_example_executes_every_improvement():
    rows = _load("anytime_soc_vs_aet").main(["--agents", "25", "--time-limit", "2"])
    assert rows, "LNS yielded no plan"
    socs = [soc for _, soc, _ in rows]
    assert socs == sorted(socs, reverse=True) and len(set(socs)) == len(socs)
    assert all(aet > 0 for _, _, aet in rows)


def test_external_plan_example(movingai, smart_plans):
    row = _load("external_plan").main(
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


def test_planner_baselines_example_covers_every_planner_and_model():
    from mapf_gym.planners import available, available_models

    rows = _load("planner_baselines").main(["--quick"])
    assert len(rows) == len(available()) * len(available_models())
    done = [r for r in rows if "error" not in r]
    assert len(done) >= len(available()) * 2  # standard and rotation are everywhere
    assert all(r["status"] == "completed" and r["contacts"] == 0 for r in done)


def test_custom_planner_example_plugs_a_planner_into_the_env():
    rows = _load("custom_planner").main([])
    assert rows["one-at-a-time"]["status"] == rows["pp"]["status"] == "completed"
    assert rows["one-at-a-time"]["soc"] >= rows["pp"]["soc"]


@pytest.mark.slow
def test_train_executor_example_quick_improves_the_return(tmp_path):
    out = _load("train_executor_sb3").main(
        ["--quick", "--episodes", "3", "--out", str(tmp_path / "curve.png")]
    )
    curve = out["curve"]
    assert curve[-1][1] > curve[0][1]  # PPO's return improved over its start
    assert out["png"].stat().st_size > 0
    table = out["table"]
    assert table["ADGPolicy"]["completed"] == 1.0 and table["ADGPolicy"]["contacts"] == 0


@pytest.mark.slow
def test_train_switcher_example_quick_compares_with_every_executor():
    """The quick form, shortened: PPO and adg/btpg/stpg on unseen seeds, all safe and finite."""
    out = _load("train_switcher_sb3").main(["--quick", "--steps", "2048", "--episodes", "2"])
    table = out["table"]
    assert list(table) == ["PPO switcher", "adg", "btpg", "stpg"]
    for name, row in table.items():
        assert row["completed"] == 1.0 and row["contacts"] == 0, name
        assert 0 < row["aet"] < math.inf, name
    steps = [s for s, _ in out["curve"]]
    assert len(steps) == 3 and steps[0] == 0 < steps[1] < steps[2]  # two chunks of PPO
