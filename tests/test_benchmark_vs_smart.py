"""``benchmarks/vs_smart.py`` without a SMART build: what it gives SMART and reads back.

The ARGoS experiment it writes, SMART's server command line, the parsing of the server's
output, plan selection and model ratios. ``assets/smart/wait-at-midpoint-testbed.stdout``
is the stdout of SMART's ``ADG_server`` (github smart-mapf/smart, built as the README says)
on ``assets/smart/wait-at-midpoint.paths.txt`` with SMART's shipped robot, recorded as is.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from mapf_gym.adg import build_adg
from mapf_gym.execution import execute
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan.io import read_plan
from mapf_gym.robot import RobotModel

ASSETS = Path(__file__).resolve().parent / "assets" / "smart"


@pytest.fixture(scope="module")
def vs(load_script):
    return load_script("benchmarks/vs_smart.py")


def _config(vs, robot, starts=((0, 0), (3, 2))):
    free = np.ones((3, 4), dtype=bool)
    free[1, 2] = False  # cell (x=2, y=1)
    lib = Path("/smart/build/client/controllers/footbot_diffusion/libfootbot_diffusion.so")
    return ET.fromstring(vs.argos_config(GridMap(free), list(starts), robot, 1234, lib))


def test_argos_experiment_is_smarts_one_threaded_headless(vs):
    root = _config(vs, RobotModel.testbed())
    assert root.find("framework/system").get("threads") == "0"
    exp = root.find("framework/experiment")
    assert exp.get("ticks_per_second") == "10" and exp.get("length") == "0"
    assert root.find("visualization") is None
    ctrl = root.find("controllers/footbot_diffusion_controller")
    assert (
        ctrl.get("library")
        == "/smart/build/client/controllers/footbot_diffusion/libfootbot_diffusion"
    )
    params = ctrl.find("params")
    assert params.get("portNumber") == "1234" and params.get("alpha") == "7.5"
    assert (params.get("velocity"), params.get("acceleration"), params.get("omega")) == (
        "2.0",
        "0.5",
        "1.57",
    )
    assert root.find("physics_engines/dynamics2d") is not None


def test_argos_experiment_takes_the_robots_parameters(vs):
    params = _config(vs, RobotModel.stated()).find(
        "controllers/footbot_diffusion_controller/params"
    )
    assert float(params.get("velocity")) == 0.5 and float(params.get("acceleration")) == 0.4
    assert float(params.get("omega")) == pytest.approx(math.radians(30))


def test_argos_arena_is_in_smarts_frame(vs):
    # SMART's ToArgos.py: x_argos = -row, y_argos = -column; arena height x width, centred
    root = _config(vs, RobotModel.testbed())
    arena = root.find("arena")
    assert arena.get("size") == "3,4,1" and arena.get("center") == "-1.0,-1.5,0"
    boxes = arena.findall("box")
    assert [b.get("id") for b in boxes] == ["box_2_1"]
    assert boxes[0].find("body").get("position") == "-1,-2,0"
    bots = arena.findall("foot-bot")
    assert [b.get("id") for b in bots] == ["fb_0_0", "fb_3_2"]
    assert [b.find("body").get("position") for b in bots] == ["0,0,0", "-2,-3,0"]
    assert {b.find("body").get("orientation") for b in bots} == {"0,0,0"}  # facing north


def test_server_command_is_run_sims(vs):
    cmd = vs.server_command(Path("/s"), Path("p.txt"), 99, Path("/tmp/x"), "m", Path("s.scen"))
    assert cmd[0] == "/s/build/server/ADG_server"
    assert cmd[1:] == ["-p", "p.txt", "-n", "99", "-o", "/tmp/x/stats.csv", "-m", "m", "-s",
                       "s.scen", "--method_name=mapf-gym", "--flip_coord=0",
                       "--sim_dt=0.1"]  # fmt: skip


def test_a_recorded_smart_run_parses_and_our_adg_and_testbed_agree_with_it(vs):
    summary = vs.parse_server_output((ASSETS / "wait-at-midpoint-testbed.stdout").read_text())
    assert summary[vs.AET_KEY] == 5.9 and summary["number of agent"] == 2
    plan = read_plan(ASSETS / "wait-at-midpoint.paths.txt")
    cells = [p.cells for p in plan.paths]
    inst = Instance(
        GridMap(np.ones((8, 8), dtype=bool)), [c[0] for c in cells], [c[-1] for c in cells]
    )
    adg = build_adg(plan, inst)  # SMART's half-cell moves and its dependency rule
    assert adg.num_actions == summary["#Nodes"]
    assert int(np.count_nonzero(adg.kind != 0)) == summary["#Rotate"]
    assert adg.num_type2_dense == summary["#type-2 edges"]
    res = execute(plan, inst, RobotModel.testbed(), profile="testbed")
    assert res.aet == pytest.approx(summary[vs.AET_KEY], abs=0.1)
    assert res.finish_times.max() == pytest.approx(summary["simulated makespan seconds"], abs=0.1)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "Invalid MAPF plan: Invalid Plan\n",
        '{"simulated average sum of cost seconds": \n',  # cut off by a crash
        '{"number of agent": 2}\n',
    ],
)
def test_server_output_without_a_summary_gives_none(vs, text):
    assert vs.parse_server_output(text) is None


def test_shared_plans_are_chosen_by_robot_count_and_name(vs, tmp_path):
    (tmp_path / "smart-plans").mkdir()
    for name in ("a-random-1-20", "a-random-1-500", "b-c-random-2-50", "README"):
        (tmp_path / "smart-plans" / f"{name}.paths.txt").write_text("")
    got = vs.shared_plans(tmp_path, 100)
    assert [(p.name, m, s, n) for p, m, s, n in got] == [
        ("a-random-1-20.paths.txt", "a", "1", 20),
        ("b-c-random-2-50.paths.txt", "b-c", "2", 50),
    ]
    assert [p.name for p, *_ in vs.shared_plans(tmp_path, 100, only="b-c")] == [
        "b-c-random-2-50.paths.txt"
    ]


def test_model_ratios_pair_rotation_with_standard_per_instance(vs, capsys):
    def row(scen, model, smart, ideal):
        plan = f"m-random-{scen}-50-pbs-{model}.paths.txt"
        return {"plan": plan, "model": model, "robot": "stated", "smart": smart, "ideal": ideal,
                "testbed": ideal}  # fmt: skip

    rows = [row(1, "standard", 100.0, 90.0), row(1, "rotation", 80.0, 81.0),
            row(2, "standard", 50.0, 40.0), row(2, "rotation", 45.0, 36.0),
            row(3, "standard", None, 10.0)]  # fmt: skip
    got = vs.model_ratios(rows)
    assert got["stated", "smart"] == pytest.approx((0.8 + 0.9) / 2)
    assert got["stated", "ideal"] == pytest.approx((0.9 + 0.9) / 2)
    assert "over 2 instances" in capsys.readouterr().out


def test_without_a_build_it_says_why_and_exits_0(vs, tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("SMART_DIR", raising=False)
    assert vs.main([]) == 0
    assert capsys.readouterr().out.startswith("SKIP: no SMART build given")
    assert vs.main(["--smart", str(tmp_path), "--argos", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "incomplete SMART build" in out and "ADG_server" in out and "libfootbot_diffusion" in out


def test_ours_only_runs_both_profiles_on_a_shared_plan(vs, shared, tmp_path):
    out = tmp_path / "rows.json"
    args = ["--ours-only", "--no-pbs", "--shared", str(shared), "--max-robots", "20",
            "--only", "empty-32-32", "--robots", "testbed", "--json", str(out)]  # fmt: skip
    assert vs.main(args) == 0
    (row,) = json.loads(out.read_text())
    assert row["plan"] == "empty-32-32-random-1-20.paths.txt" and row["smart"] is None
    assert row["testbed"] > row["ideal"] > 0
