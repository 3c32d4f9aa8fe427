"""The ``mapf-gym data`` subcommand, driven through its own parser (as main() does)."""

import argparse
import functools
import http.server
import importlib.util
import json
import threading
import zipfile

import pytest

from mapf_gym.cli import data as data_cli
from mapf_gym.cli.common import report_error
from mapf_gym.errors import MAPFGymError


def run(argv):
    """Parse and run like ``mapf_gym.cli.main`` does, for the data command alone."""
    parser = argparse.ArgumentParser(prog="mapf-gym")
    sub = parser.add_subparsers(dest="command")
    data_cli.register(sub)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except MAPFGymError as exc:
        return report_error(exc, getattr(args, "json", False))


@pytest.fixture
def served(movingai, tmp_path):
    root = tmp_path / "served"
    root.mkdir()
    with zipfile.ZipFile(root / "mapf-map.zip", "w") as zf:
        zf.write(movingai / "maps" / "maze-32-32-4.map", "mapf-map/maze-32-32-4.map")
    with zipfile.ZipFile(root / "mapf-scen-random.zip", "w") as zf:
        zf.write(
            movingai / "scens" / "maze-32-32-4-random-1.scen",
            "scen-random/maze-32-32-4-random-1.scen",
        )
    with zipfile.ZipFile(root / "mapf-scen-even.zip", "w") as zf:
        zf.write(
            movingai / "scens" / "maze-32-32-4-even-1.scen", "scen-even/maze-32-32-4-even-1.scen"
        )
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(root))
    handler.log_message = lambda *a: None
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}"
    httpd.shutdown()
    httpd.server_close()
    thread.join(5)


def test_fetch_json_then_list(served, tmp_path, capsys, monkeypatch):
    dest = tmp_path / "data"
    assert run(["data", "fetch", "--url", served, "--dest", str(dest), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["dest"] == str(dest) and [a["status"] for a in out["archives"]] == ["downloaded"] * 3
    assert run(["data", "fetch", "--url", served, "--dest", str(dest)]) == 0
    captured = capsys.readouterr()
    assert "present" in captured.err and str(dest) in captured.out
    monkeypatch.setenv("MAPF_GYM_DATA", str(dest))
    assert run(["data", "list", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    assert listing["data_dir"] == str(dest)
    rows = {r["name"]: r for r in listing["maps"]}
    assert set(rows) == {
        "empty-32-32",
        "random-64-64-10",
        "room-64-64-16",
        "den312d",
        "maze-32-32-4",
        "warehouse-10-20-10-2-1",
    }
    maze = rows["maze-32-32-4"]
    assert maze["available"] and maze["path"].endswith("mapf-map/maze-32-32-4.map")
    assert not maze["generated"] and maze["scenarios"] == {"random": 1, "even": 1}
    assert (
        rows["warehouse-10-20-10-2-1"]["generated"]
        and rows["warehouse-10-20-10-2-1"]["alias"] == "warehouse"
    )
    den = rows["den312d"]
    assert not den["available"] and not den["generated"] and not den["generatable"]
    assert run(["data", "list"]) == 0
    text = capsys.readouterr().out
    assert (
        "generated" in text and "missing (mapf-gym data fetch)" in text and "maze-32-32-4" in text
    )


def test_fetch_network_error_exit_2_no_traceback(tmp_path, capsys):
    code = run(
        [
            "data",
            "fetch",
            "--url",
            "http://127.0.0.1:9/",
            "--dest",
            str(tmp_path),
            "--timeout",
            "3",
            "--json",
        ]
    )
    captured = capsys.readouterr()
    assert code == 2
    payload = json.loads(captured.out)
    assert (
        payload["error"] == "DataNotFoundError"
        and "http://127.0.0.1:9/mapf-map.zip" in payload["message"]
    )
    assert "Traceback" not in captured.err and "mapf-gym: error:" in captured.err


def test_path(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MAPF_GYM_DATA", str(tmp_path / "p"))
    assert run(["data", "path"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "p")
    assert run(["data", "path", "--json", "--data-dir", str(tmp_path)]) == 0
    assert json.loads(capsys.readouterr().out) == {"data_dir": str(tmp_path), "exists": True}


@pytest.mark.skipif(
    any(importlib.util.find_spec(f"mapf_gym.cli.{name}") is None for name in ("validate", "data")),
    reason="not every registered CLI module exists yet",
)
def test_registered_in_main(tmp_path, capsys):
    from mapf_gym.cli import COMMANDS, main

    assert "data" in COMMANDS
    assert main(["data", "path", "--data-dir", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path)
