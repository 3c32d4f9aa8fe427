"""The ``mapf-gym plan`` subcommand."""

from __future__ import annotations

import json

import pytest

from mapf_gym.cli import main
from mapf_gym.cli.plan import parse_options
from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, write_map, write_scen
from mapf_gym.plan import validate
from mapf_gym.plan.io import read_plan


@pytest.fixture()
def files(tmp_path):
    grid = GridMap.from_ascii(
        """
        ........
        .@@..@@.
        ........
        ........
        """,
        name="tiny",
    )
    inst = Instance(grid, [[0, 0], [7, 0], [0, 3]], [[7, 3], [0, 2], [4, 0]])
    write_map(grid, tmp_path / "tiny.map")
    write_scen(inst, tmp_path / "tiny.scen", map_file="tiny.map")
    return tmp_path, inst


def _run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("planner", ["pp", "pp-restarts", "pbs"])
@pytest.mark.parametrize("model", ["standard", "rotation"])
def test_plan_json_and_out_files(files, capsys, planner, model):
    tmp, inst = files
    for suffix in (".json", ".txt"):
        out = tmp / f"plan{suffix}"
        code, stdout, _ = _run(
            capsys, "plan", "--map", str(tmp / "tiny.map"), "--scen", str(tmp / "tiny.scen"),
            "--planner", planner, "--model", model, "--k", "1", "--time-limit", "2",
            "--seed", "3", "--out", str(out), "--json", "--quiet",
        )  # fmt: skip
        assert code == 0
        data = json.loads(stdout)
        assert data["status"] == "solved" and data["valid"] is True
        assert data["planner"] == planner and data["model"] == model and data["k"] == 1
        assert {"soc", "makespan", "runtime", "low_level_calls", "expanded"} <= set(data)
        plan = read_plan(out)
        if suffix == ".json":
            assert plan.model == model and plan.has_headings == (model == "rotation")
        assert plan.soc == data["soc"]
        assert validate(plan, inst, k=1).valid


def test_plan_text_output_and_progress(files, capsys):
    tmp, _ = files
    code, stdout, stderr = _run(
        capsys, "plan", "--map", str(tmp / "tiny.map"), "--scen", str(tmp / "tiny.scen"),
        "--planner", "pp-restarts", "--time-limit", "0.5", "-O", "max_restarts=3",
    )  # fmt: skip
    assert code == 0
    assert "status: solved" in stdout and "sum of costs:" in stdout
    assert "[pp-restarts]" in stderr and "best soc" in stderr


def test_plan_not_solved_exit_1(tmp_path, capsys):
    grid = GridMap.from_ascii("....", name="line")
    inst = Instance(grid, [[0, 0], [3, 0]], [[3, 0], [0, 0]])
    write_map(grid, tmp_path / "line.map")
    write_scen(inst, tmp_path / "line.scen", map_file="line.map")
    code, stdout, _ = _run(
        capsys, "plan", "--map", str(tmp_path / "line.map"), "--scen", str(tmp_path / "line.scen"),
        "--planner", "pbs", "--json", "--quiet",
    )  # fmt: skip
    assert code == 1
    assert json.loads(stdout)["status"] == "failed"


def test_plan_bad_input_exit_2(files, capsys):
    tmp, _ = files
    base = ["plan", "--map", str(tmp / "tiny.map"), "--scen", str(tmp / "tiny.scen"), "--quiet"]
    assert _run(capsys, *base, "--planner", "nope")[0] == 2
    assert _run(capsys, *base, "--model", "teleport")[0] == 2
    assert _run(capsys, *base, "--k", "0.5")[0] == 2
    assert _run(capsys, *base, "--agents", "0")[0] == 2
    assert _run(capsys, *base, "--time-limit", "0")[0] == 2
    assert _run(capsys, *base, "-O", "junk")[0] == 2
    assert _run(capsys, *base, "--agents", "99")[0] == 2
    code, _, err = _run(capsys, "plan", "--map", str(tmp / "missing.map"), "--quiet")
    assert code == 2 and "missing.map" in err


def test_parse_options_rejects_malformed():
    with pytest.raises(ConfigError):
        parse_options(["=3"])
