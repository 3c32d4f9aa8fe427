"""Tests of ``mapf-gym execute`` and ``mapf-gym run``."""

import json

import pytest

from mapf_gym.cli import main
from mapf_gym.maps import GridMap, Instance, write_map, write_scen
from mapf_gym.plan import Plan, write_plan

GRID = GridMap.from_ascii(
    """
    .....
    ..@..
    .....
    """,
    name="tiny",
)
INSTANCE = Instance(GRID, [(0, 0), (4, 2)], [(2, 0), (4, 0)])
PLAN = Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0)], [(4, 2), (4, 1), (4, 1), (4, 0)]])
KEYS = (
    "aet",
    "makespan",
    "status",
    "contacts",
    "wall_contacts",
    "min_separation",
    "sim_time",
    "wall_time",
    "finish_times",
)


@pytest.fixture
def args(tmp_path):
    write_map(GRID, tmp_path / "tiny.map")
    write_scen(INSTANCE, tmp_path / "tiny.scen", "tiny.map")
    write_plan(PLAN, tmp_path / "plan.txt")
    return ["--map", str(tmp_path / "tiny.map"), "--scen", str(tmp_path / "tiny.scen"),
            "--plan", str(tmp_path / "plan.txt")]  # fmt: skip


def _json(capsys, argv, code=0):
    assert main(argv) == code
    out = capsys.readouterr().out
    return json.loads(out)


def test_execute_json_has_every_key_and_adg_features(args, capsys):
    d = _json(capsys, ["execute", *args, "--json"])
    for key in KEYS:
        assert key in d
    assert d["status"] == "completed" and d["contacts"] == 0 and len(d["finish_times"]) == 2
    assert d["aet"] == pytest.approx(sum(d["finish_times"]) / 2)
    assert "type2_edges" in d and "critical_path" in d and d["adg_makespan"] == 3


def test_execute_text_report(args, capsys):
    assert main(["execute", *args]) == 0
    out = capsys.readouterr().out
    assert "AET:" in out and "makespan:" in out and "status:          completed" in out
    assert "ADG features:" in out and "type2_edges" in out


def test_execute_with_delays_is_seeded(args, capsys):
    argv = ["execute", *args, "--delay-prob", "0.5", "--delay-duration", "2", "--json"]
    a = _json(capsys, [*argv, "--seed", "1"])
    b = _json(capsys, [*argv, "--seed", "1"])
    base = _json(capsys, ["execute", *args, "--json"])
    assert a["aet"] == b["aet"] and a["aet"] > base["aet"]


def test_execute_writes_gif_and_html(args, tmp_path, capsys):
    gif, html = tmp_path / "out.gif", tmp_path / "out.html"
    d = _json(capsys, ["execute", *args, "--gif", str(gif), "--html", str(html), "--json"])
    assert gif.stat().st_size > 0 and html.read_text().lstrip().lower().startswith("<!doctype")
    assert d["gif"] == str(gif) and d["html"] == str(html)


def test_execute_rejects_invalid_plan_and_bad_options(args, tmp_path, capsys):
    write_plan(
        Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0)], [(4, 2), (3, 2), (2, 2)]]),
        tmp_path / "wrong_goal.txt",
    )
    wrong = [*args[:4], "--plan", str(tmp_path / "wrong_goal.txt")]
    assert main(["execute", *wrong]) == 1
    assert "invalid plan" in capsys.readouterr().err
    assert main(["execute", *args, "--delay-prob", "-1"]) == 2
    assert "--delay-prob" in capsys.readouterr().err
    (tmp_path / "garbage.txt").write_text("Agent 0:(0,0,0)->(1,0\n")
    assert main(["execute", *args[:4], "--plan", str(tmp_path / "garbage.txt"), "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"] == "PlanFormatError"


def test_execute_stall_exits_one(args, capsys):
    d = _json(capsys, ["execute", *args, "--max-time", "2", "--json"], code=1)
    assert d["status"] == "timeout" and d["aet"] is None and "time limit" in d["message"]


def test_run_plans_executes_and_writes_default_replay(args, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    d = _json(capsys, ["run", *args[:4], "--agents", "2", "--json"])
    assert d["status"] == "completed" and d["planner"] == "pp" and d["model"] == "standard"
    assert d["robots"] == 2 and (tmp_path / "mapf-gym-run.html").is_file()
    for key in KEYS:
        assert key in d


def test_run_other_model_and_no_replay(args, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    d = _json(
        capsys, ["run", *args[:4], "--agents", "2", "--model", "rotation", "--no-replay", "--json"]
    )
    assert d["status"] == "completed" and d["model"] == "rotation"
    assert not (tmp_path / "mapf-gym-run.html").exists()


@pytest.mark.slow
def test_run_with_no_arguments_is_the_main_job(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    d = _json(capsys, ["run", "--json"])
    assert d["status"] == "completed" and d["robots"] == 100 and d["planner"] == "pp"
    assert d["map"].startswith("warehouse") and d["contacts"] == 0
    assert (tmp_path / "mapf-gym-run.html").stat().st_size > 10_000


def test_run_reports_a_planner_without_plan(tmp_path, capsys):
    corridor = GridMap.from_ascii("...", name="corridor")
    write_map(corridor, tmp_path / "corridor.map")
    write_scen(
        Instance(corridor, [(0, 0), (2, 0)], [(2, 0), (0, 0)]), tmp_path / "c.scen", "corridor.map"
    )
    argv = [
        "run",
        "--map",
        str(tmp_path / "corridor.map"),
        "--scen",
        str(tmp_path / "c.scen"),
        "--agents",
        "2",
        "--time-limit",
        "2",
        "--no-replay",
    ]
    assert main(argv) == 1  # a failed run, not bad input
    assert "found no plan" in capsys.readouterr().err
