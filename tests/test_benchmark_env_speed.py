"""benchmarks/env_speed.py runs both envs on the same episodes and reports sane figures."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load():
    spec = importlib.util.spec_from_file_location("env_speed", ROOT / "benchmarks" / "env_speed.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_env_speed_measures_parallel_and_joint_envs(capsys):
    rows = _load().main(["--robots", "10", "--steps", "20", "--rounds", "1",
                         "--envs", "parallel", "joint"])  # fmt: skip
    assert [(r["env"], r["mode"]) for r in rows] == [
        ("parallel", "hold"), ("parallel", "velocity"), ("joint", "hold"), ("joint", "velocity")
    ]  # fmt: skip
    for r in rows:
        assert r["env_ms"] > 0 and r["exec_ms"] > 0 and math.isfinite(r["ratio"])
        assert r["agent_steps_per_s"] == 10 / (r["env_ms"] / 1e3)
    assert "joint" in capsys.readouterr().out
