"""benchmarks/env_speed.py runs both envs on the same episodes and reports sane figures."""

from __future__ import annotations

import math


def test_env_speed_measures_parallel_and_joint_envs(load_script, capsys):
    bench = load_script("benchmarks/env_speed.py")
    rows = bench.main(["--robots", "10", "--steps", "20", "--rounds", "1",
                       "--envs", "parallel", "joint"])  # fmt: skip
    assert [(r["env"], r["mode"]) for r in rows] == [
        ("parallel", "hold"), ("parallel", "velocity"), ("joint", "hold"), ("joint", "velocity")
    ]  # fmt: skip
    for r in rows:
        assert r["env_ms"] > 0 and r["exec_ms"] > 0 and math.isfinite(r["ratio"])
        assert r["agent_steps_per_s"] == 10 / (r["env_ms"] / 1e3)
    assert "joint" in capsys.readouterr().out
