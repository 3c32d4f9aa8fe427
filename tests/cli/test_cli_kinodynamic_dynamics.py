"""`mapf-gym validate` / `execute` check kinodynamic plans against the robot's dynamics."""

from __future__ import annotations

import json

from mapf_gym.cli import main
from mapf_gym.maps import GridMap, write_map
from mapf_gym.maps.instance import Instance
from mapf_gym.maps.movingai import write_scen
from mapf_gym.plan import Plan, RobotPath, write_plan


def _files(tmp_path, times):
    grid = GridMap.from_ascii("....", name="line")
    write_map(grid, tmp_path / "line.map")
    write_scen(Instance(grid, [[0, 0]], [[3, 0]]), tmp_path / "line.scen", "line.map")
    # facing east from the start so no turn is needed
    path = RobotPath([[0, 0], [1, 0], [2, 0], [3, 0]], times, [1, 1, 1, 1])
    write_plan(Plan((path,), model="kinodynamic"), tmp_path / "p.json")
    return [str(tmp_path / n) for n in ("line.map", "line.scen", "p.json")]


def test_too_fast_kinodynamic_plan_is_invalid(tmp_path, capsys):
    m, s, p = _files(tmp_path, [0.0, 0.1, 0.2, 0.3])  # 3 m in 0.3 s: impossible
    assert main(["validate", "--map", m, "--scen", s, "--plan", p, "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert not out["valid"] and any("robot 0" in e for e in out["errors"])
    assert main(["execute", "--map", m, "--scen", s, "--plan", p]) == 1


def test_feasible_kinodynamic_plan_is_valid(tmp_path, capsys):
    m, s, p = _files(tmp_path, [0.0, 2.625, 4.625, 7.25])  # the rest-to-rest 3-cell move
    assert main(["validate", "--map", m, "--scen", s, "--plan", p, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["valid"]
