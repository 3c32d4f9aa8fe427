"""Bad command lines fail fast and clearly: checked numbers, replay paths, missing data,
exit codes per error kind, a closed stdout, a light ``--help``."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import mapf_gym.cli.execute as cli_execute
import mapf_gym.cli.plan as cli_plan
import mapf_gym.maps.benchmarks as benchmarks
import mapf_gym.maps.resolve as resolve
import mapf_gym.planners as planners
import mapf_gym.textio as textio
from mapf_gym.cli import main
from mapf_gym.cli.common import exit_code, non_negative_float, positive_int, report_error
from mapf_gym.cli.plan import parse_options
from mapf_gym.errors import (
    ADGCycleError,
    ConfigError,
    DataNotFoundError,
    ExecutionError,
    InvalidPlanError,
    MapFormatError,
    NoSolutionError,
    PlanFormatError,
    PlannerTimeoutError,
)
from mapf_gym.maps import GridMap, Instance, generate_map, write_scen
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
WAREHOUSE = "warehouse-10-20-10-2-1"


def _run(capsys, argv):
    code = main(argv)
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def _forbid(monkeypatch, module, name):
    """Make ``module.name`` fail the test if called: the error must come before that work."""

    def called(*args, **kwargs):
        raise AssertionError(f"{name} ran before the bad option was reported")

    monkeypatch.setattr(module, name, called)


# ------------------------------------------------------------------ numeric options
PLAN_INPUT = ["--map", "m.map", "--plan", "p.txt"]  # never read: the option fails first
BAD_NUMBERS = [
    ("execute", "--delay-prob", "nan"),
    ("execute", "--delay-prob", "inf"),
    ("execute", "--delay-prob", "-1"),
    ("execute", "--delay-duration", "nan"),
    ("execute", "--speed-noise", "nan"),
    ("execute", "--latency", "nan"),
    ("execute", "--latency-jitter", "inf"),
    ("execute", "--stall-time", "0"),
    ("execute", "--max-time", "nan"),
    ("execute", "--seed", "-1"),
    ("execute", "--seed", "1.5"),
    ("execute", "--agents", "-1"),
    ("validate", "--k", "inf"),
    ("validate", "--k", "nan"),
    ("adg", "--agents", "x"),
    ("run", "--agents", "0"),
    ("run", "--time-limit", "inf"),
    ("run", "--seed", "-1"),
    ("plan", "--k", "nan"),
    ("plan", "--k", "inf"),
    ("plan", "--time-limit", "inf"),
    ("plan", "--time-limit", "0"),
    ("plan", "--seed", "-1"),
    ("plan", "--agents", "0"),
    ("data fetch", "--timeout", "nan"),
]


def _command(command):
    words = command.split()
    needs_plan = words[0] in ("execute", "validate", "adg")
    return [*words, *(PLAN_INPUT if needs_plan else ["--map", "m.map"] * (words[0] == "plan"))]


@pytest.mark.parametrize(("command", "option", "value"), BAD_NUMBERS)
def test_bad_numbers_are_usage_errors_naming_the_option(capsys, command, option, value):
    code, out, err = _run(capsys, [*_command(command), option, value])
    assert code == 2 and out == ""
    assert f"argument {option}: must be" in err and repr(value) in err
    assert len(err.splitlines()) == 1 and "--help')" in err  # one line with a hint


def test_bad_number_with_json_prints_one_error_object(capsys):
    code, out, _ = _run(capsys, [*_command("execute"), "--delay-prob", "nan", "--json"])
    d = json.loads(out)
    assert code == 2 and d["error"] == "UsageError" and "--delay-prob" in d["message"]


def test_argparse_errors_exit_2_without_systemexit(capsys):
    code, out, err = _run(capsys, ["validate", "--plan", "p.txt", "--json"])
    assert code == 2 and "--map" in err and json.loads(out)["error"] == "UsageError"
    code, _, err = _run(capsys, ["plan", "--map", "m", "--bogus"])
    assert code == 2 and "unrecognized arguments: --bogus" in err


def test_number_types_accept_good_values():
    assert non_negative_float("0") == 0.0 and non_negative_float("2.5") == 2.5
    assert positive_int("3") == 3


def test_planner_options_and_time_limit_must_be_finite():
    with pytest.raises(ConfigError, match="finite"):
        parse_options(["weight=nan"])
    inst = Instance(GridMap.from_ascii("...."), [[0, 0]], [[3, 0]])
    for bad in (float("inf"), float("nan"), 0.0, "5"):
        with pytest.raises(ConfigError, match="time_limit must be a finite number"):
            planners.get("pp").solve(inst, time_limit=bad)


# ------------------------------------------------------------------ output paths
def test_replay_paths_checked_before_any_work(files, tmp_path, capsys, monkeypatch):
    _forbid(monkeypatch, cli_execute, "load_plan_and_instance")
    _forbid(monkeypatch, planners, "get")
    (tmp_path / "adir").mkdir()
    cases = [
        ("--gif", tmp_path / "adir", "is a directory"),
        ("--html", tmp_path / "adir", "is a directory"),
        ("--html", tmp_path / "nonexistent" / "x.html", "does not exist"),
    ]
    for option, path, why in cases:
        for command in (["execute", *files], ["run", *files[:4]]):
            code, _, err = _run(capsys, [*command, option, str(path)])
            assert code == 2 and f"{option} {path}" in err and why in err


def test_plan_out_checked_before_planning(files, tmp_path, capsys, monkeypatch):
    _forbid(monkeypatch, resolve, "resolve_instance")
    _forbid(monkeypatch, planners, "get")
    code, _, err = _run(capsys, ["plan", *files[:4], "--out", str(tmp_path)])
    assert code == 2 and f"--out {tmp_path}: is a directory" in err
    code, _, err = _run(capsys, ["plan", *files[:4], "--out", str(tmp_path / "no" / "p.txt")])
    assert code == 2 and "does not exist" in err


def test_unwritable_folder_or_file(files, tmp_path, capsys, monkeypatch):
    import mapf_gym.cli.common as common

    locked = tmp_path / "locked"
    locked.mkdir()
    (tmp_path / "ro.html").write_text("old")
    real = os.access
    monkeypatch.setattr(  # os.access is always True for root, so fake the permissions
        common.os,
        "access",
        lambda p, mode: Path(p).name not in ("locked", "ro.html") and real(p, mode),
    )
    code, _, err = _run(capsys, ["execute", *files, "--gif", str(locked / "x.gif")])
    assert code == 2 and f"folder {locked} is not writable" in err
    code, _, err = _run(capsys, ["execute", *files, "--html", str(tmp_path / "ro.html")])
    assert code == 2 and "file exists and is not writable" in err


def test_write_failures_during_save_are_wrapped(files, tmp_path, capsys, monkeypatch):
    # skip the early check, so the OSError comes from the writer itself
    monkeypatch.setattr(cli_execute, "check_output_path", lambda path, option: None)
    for option, kind in (("--html", "HTML"), ("--gif", "GIF")):
        code, _, err = _run(capsys, ["execute", *files, option, str(tmp_path)])
        assert code == 2 and f"cannot write {kind} {tmp_path}" in err
    monkeypatch.setattr(cli_plan, "check_output_path", lambda path, option: None)
    code, _, err = _run(capsys, ["plan", *files[:4], "--quiet", "--out", str(tmp_path)])
    assert code == 2 and f"cannot write plan file {tmp_path}" in err  # an output error
    assert "format error" not in err


# ------------------------------------------------------------------ missing data
@pytest.mark.parametrize("command", ["validate", "adg", "execute"])
def test_missing_benchmark_data_is_never_replaced_by_random(tmp_path, capsys, command):
    write_plan(PLAN, tmp_path / "plan.txt")
    empty = tmp_path / "empty"
    empty.mkdir()
    argv = [command, "--map", "warehouse", "--plan", str(tmp_path / "plan.txt")]
    code, out, err = _run(capsys, [*argv, "--data-dir", str(empty), "--json"])
    d = json.loads(out)
    assert code == 2 and d["error"] == "DataNotFoundError"
    for hint in ("mapf-gym data fetch", "MAPF_GYM_DATA", "--data-dir"):
        assert hint in d["message"] and hint in err
    assert "random instance is not a substitute" in d["message"]


def test_generated_map_with_a_scenario_file_is_fine(tmp_path, capsys):
    grid = generate_map(WAREHOUSE)
    y, x = (int(v[0]) for v in grid.free.nonzero())
    write_scen(Instance(grid, [(x, y)], [(x, y)]), tmp_path / "w.scen", f"{WAREHOUSE}.map")
    write_plan(Plan.from_cell_paths([[(x, y)]]), tmp_path / "plan.txt")
    (tmp_path / "e").mkdir()
    argv = ["validate", "--map", "warehouse", "--scen", str(tmp_path / "w.scen"),
            "--plan", str(tmp_path / "plan.txt"), "--data-dir", str(tmp_path / "e")]  # fmt: skip
    code, out, err = _run(capsys, argv)
    assert code == 0 and "valid: yes" in out and "generated map" in err


def test_resolve_instance_allow_random_false(tmp_path):
    with pytest.raises(DataNotFoundError, match="mapf-gym data fetch"):
        with pytest.warns(benchmarks.GeneratedMapWarning):
            resolve.resolve_instance("random", None, 5, tmp_path, allow_random=False)


def test_plan_input_has_no_substitute_seed(files, capsys):
    code, _, err = _run(capsys, ["validate", *files, "--seed", "3"])
    assert code == 2 and "unrecognized arguments: --seed" in err


# ------------------------------------------------------------------ exit codes
@pytest.mark.parametrize(
    ("exc", "code"),
    [
        (InvalidPlanError(["robot 0: bad"]), 1),
        (NoSolutionError("none"), 1),
        (PlannerTimeoutError("late"), 1),
        (ADGCycleError("cycle"), 1),
        (ExecutionError("stuck"), 1),
        (ConfigError("bad"), 2),
        (DataNotFoundError("missing"), 2),
        (PlanFormatError("bad", "p.txt", 3), 2),
        (MapFormatError("bad", "m.map", 1), 2),
    ],
)
def test_exit_code_per_error_kind(exc, code, capsys):
    assert exit_code(exc) == code
    assert report_error(exc, as_json=True) == code
    d = json.loads(capsys.readouterr().out)
    assert d["error"] == type(exc).__name__ and d["message"] == str(exc)


def test_cycle_error_json_keeps_robots_and_actions(capsys):
    exc = ADGCycleError("the ADG has a cycle")
    exc.robots, exc.actions = [0, 1], [(0, 2), (1, 3)]
    assert report_error(exc, as_json=True) == 1
    d = json.loads(capsys.readouterr().out)
    assert d["robots"] == [0, 1] and d["actions"] == [[0, 2], [1, 3]]


def test_help_texts_state_the_exit_codes(capsys):
    for command in ("validate", "adg", "execute", "run", "plan", "data"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "Exit code 0" in text and "2 = bad input" in text, command


# ------------------------------------------------------------------ validate details
def test_validate_reads_the_plan_once_and_counts_errors_in_english(
    files, tmp_path, capsys, monkeypatch
):
    one_wrong = Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0)], [(4, 2), (4, 1)]])
    write_plan(one_wrong, tmp_path / "plan.txt")
    reads = []
    original = textio.read_bytes

    def counting(path, *args, **kwargs):
        if Path(path).name == "plan.txt":
            reads.append(path)
        return original(path, *args, **kwargs)

    monkeypatch.setattr(textio, "read_bytes", counting)
    monkeypatch.setattr(Path, "read_text", lambda self, *a, **k: pytest.fail("read_text"))
    code, out, _ = _run(capsys, ["validate", *files])
    assert code == 1 and len(reads) == 1
    assert "valid: no (1 error found)" in out


# ------------------------------------------------------------------ process level
CLI = [sys.executable, "-c", "import sys; from mapf_gym.cli import main; sys.exit(main())"]


def test_closed_stdout_exits_quietly(files):
    proc = subprocess.Popen(
        [*CLI, "validate", *files, "--json"], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()  # the reader goes away before the command prints
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and "BrokenPipe" not in err


def test_help_does_not_import_numba():
    code = (
        "import sys; from mapf_gym.cli import build_parser; build_parser(); "
        "print(sorted(m for m in ('numba', 'pymunk', 'PIL') if m in sys.modules))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
