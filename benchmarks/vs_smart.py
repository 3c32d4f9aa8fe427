"""Benchmark: this package's AET against the public testbed SMART's, plan by plan.

Usage::

    python benchmarks/vs_smart.py --smart SMART_DIR [--argos ARGOS_PREFIX] [--shared PATH]
        [--max-robots 100] [--only TEXT] [--robots stated testbed] [--pbs-map random-64-64-10
        --pbs-agents 50 --pbs-scens 1 2 3 | --no-pbs] [--timeout 900] [--json OUT]

``SMART_DIR`` is a SMART checkout built by its README (``SMART_DIR/build/server/ADG_server``
and ``SMART_DIR/build/client/controllers/footbot_diffusion/libfootbot_diffusion.so``; see
the README section "Comparing with SMART" for the build, ARGoS3 included). ``--argos`` is
the ARGoS3 install prefix (default: ``argos3`` on ``PATH``). Without ``--smart`` (or
``$SMART_DIR``) the script prints why it skips and exits 0.

For each plan file (the shared ``smart-plans`` up to ``--max-robots`` robots, plus PBS plans
of this package on the standard and rotation models, written as ``Agent i:(x,y,t)->``
files) and each robot parameter set (``stated``: 0.5 m/s, 0.4 m/s^2, 30 deg/s; ``testbed``:
SMART's shipped 2.0 m/s, 0.5 m/s^2, 1.57 rad/s), it runs SMART headless (its ADG server and
ARGoS3 with its foot-bot controller, configured like SMART's ``run_sim.py`` does, one thread
for reproducibility) and this package under the ``ideal`` and ``testbed`` execution
profiles on the same file, and prints per plan the AETs and the ratios to SMART's; then,
for the PBS plans, the model ratio (rotation AET / standard AET) per executor. Plans with a
robot whose start is its goal are skipped (SMART waits for ever on them); a SMART run that
crashes or exceeds ``--timeout`` is reported as failed. Robots start facing north, as
SMART's do. Figures are simulated seconds, independent of machine load. ``--ours-only``
prints this package's side alone (no SMART needed): both profiles and their ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from mapf_gym.execution import execute
from mapf_gym.maps import load_instance
from mapf_gym.plan.io import read_plan, write_plan
from mapf_gym.robot import RobotModel

SERVER = Path("build/server/ADG_server")
CONTROLLER = Path("build/client/controllers/footbot_diffusion/libfootbot_diffusion.so")
PLAN_NAME = re.compile(r"(.+)-random-(\d+)-(\d+)\.paths\.txt$")
#: The key of the AET in SMART's server summary (:func:`parse_server_output`).
AET_KEY = "simulated average sum of cost seconds"


def shared_dir(arg: str | None) -> Path:
    """The shared data folder (``smart-plans``, ``movingai``)."""
    for c in (
        arg,
        os.environ.get("MAPF_GYM_SHARED"),
        Path(__file__).resolve().parents[2] / "shared",
    ):
        if c and (Path(c) / "smart-plans").is_dir():
            return Path(c)
    raise SystemExit("shared data not found: pass --shared or set MAPF_GYM_SHARED")


def smart_build(args: argparse.Namespace) -> tuple[Path, str] | None:
    """``(SMART_DIR, argos3 executable)``, or ``None`` (after saying why) to skip."""
    root = args.smart or os.environ.get("SMART_DIR")
    if not root:
        print("SKIP: no SMART build given (--smart SMART_DIR or $SMART_DIR); see the README "
              "section 'Comparing with SMART' for how to build it")  # fmt: skip
        return None
    root = Path(root)
    missing = [str(root / p) for p in (SERVER, CONTROLLER) if not (root / p).is_file()]
    argos = str(Path(args.argos) / "bin" / "argos3") if args.argos else "argos3"
    if not args.argos and not any((Path(d) / argos).is_file() for d in os.get_exec_path()):
        missing.append("argos3 (on PATH, or --argos PREFIX)")
    if missing:
        print(f"SKIP: incomplete SMART build, missing: {', '.join(missing)}")
        return None
    return root, argos


def argos_env(args: argparse.Namespace) -> dict[str, str]:
    """The environment ARGoS3 needs to find its libraries and plugins."""
    env = dict(os.environ)
    if args.argos:
        lib = str(Path(args.argos) / "lib" / "argos3")
        env["LD_LIBRARY_PATH"] = os.pathsep.join(filter(None, [lib, env.get("LD_LIBRARY_PATH")]))
        env["ARGOS_PLUGIN_PATH"] = lib
    return env


def argos_config(grid, starts, robot: RobotModel, port: int, library: Path) -> str:
    """An ARGoS3 experiment for SMART's controller (SMART's frame: x = -row, y = -col)."""
    root = ET.Element("argos-configuration")
    fw = ET.SubElement(root, "framework")
    ET.SubElement(fw, "system", threads="0")
    ET.SubElement(fw, "experiment", length="0", ticks_per_second="10", random_seed="124")
    ctrl = ET.SubElement(ET.SubElement(root, "controllers"), "footbot_diffusion_controller",
                         id="fdc", library=str(library.with_suffix("")))  # fmt: skip
    ET.SubElement(ET.SubElement(ctrl, "actuators"), "differential_steering",
                  implementation="default")  # fmt: skip
    sensors = ET.SubElement(ctrl, "sensors")
    ET.SubElement(sensors, "footbot_proximity", implementation="default", show_rays="false")
    ET.SubElement(sensors, "positioning", implementation="default")
    ET.SubElement(ctrl, "params", alpha="7.5", omega=repr(robot.max_angular_speed),
                  velocity=repr(robot.max_speed), acceleration=repr(robot.max_acceleration),
                  portNumber=str(port), outputDir="meta/")  # fmt: skip
    h, w = grid.height, grid.width
    arena = ET.SubElement(
        root, "arena", size=f"{h},{w},1", center=f"{-h / 2 + 0.5},{-w / 2 + 0.5},0"
    )
    for row, col in np.argwhere(~np.asarray(grid.free)).tolist():
        box = ET.SubElement(arena, "box", id=f"box_{col}_{row}", size="0.9,0.9,0.1",
                            movable="false")  # fmt: skip
        ET.SubElement(box, "body", position=f"{-row},{-col},0", orientation="0,0,0")
    for col, row in starts:
        bot = ET.SubElement(arena, "foot-bot", id=f"fb_{col}_{row}")
        ET.SubElement(bot, "body", position=f"{-row},{-col},0", orientation="0,0,0")
        ET.SubElement(bot, "controller", config="fdc")
    ET.SubElement(ET.SubElement(root, "physics_engines"), "dynamics2d", id="dyn2d")
    ET.SubElement(root, "media")
    return ET.tostring(root, encoding="unicode")


def free_port() -> int:
    """A TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(proc: subprocess.Popen) -> None:
    """End a process this script started (its own process group), if it still runs."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def server_command(root: Path, plan_file: Path, port: int, out_dir: Path, map_name: str,
                   scen: Path) -> list[str]:  # fmt: skip
    """SMART's ADG server command line for one plan file, as SMART's ``run_sim.py`` builds it.

    Plan files are ``Agent i:(x,y,t)->`` with x the column (``--flip_coord=0``), one 0.1 s
    control step per simulated step (``--sim_dt``, ARGoS's 10 ticks per second).
    """
    return [str(root / SERVER), "-p", str(plan_file), "-n", str(port), "-o",
            str(out_dir / "stats.csv"), "-m", map_name, "-s", str(scen),
            "--method_name=mapf-gym", "--flip_coord=0", "--sim_dt=0.1"]  # fmt: skip


def parse_server_output(text: str) -> dict | None:
    """The summary SMART's server prints when every robot has finished, or ``None``.

    It is the first stdout line that is a JSON object holding :data:`AET_KEY` (SMART's AET,
    simulated seconds: the mean over robots of the control steps until its last action was
    confirmed, times ``--sim_dt``); the lines after it repeat it in words.
    """
    for line in text.splitlines():
        if not line.startswith("{"):
            continue
        try:
            summary = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(summary, dict) and isinstance(summary.get(AET_KEY), (int, float)):
            return summary
    return None


def run_smart(build, args, plan_file: Path, inst, map_name: str, scen: Path, robot) -> float | str:
    """SMART's AET (s) for one plan file, or a string saying why it failed."""
    root, argos = build
    with tempfile.TemporaryDirectory(prefix="vs_smart_") as tmp:
        port = free_port()
        starts = [tuple(map(int, s)) for s in np.asarray(inst.starts).tolist()]
        cfg = Path(tmp) / "run.argos"
        cfg.write_text(argos_config(inst.grid, starts, robot, port, root / CONTROLLER))
        cmd = server_command(root, plan_file, port, Path(tmp), map_name, scen)
        server = subprocess.Popen(cmd, cwd=tmp, stdout=subprocess.PIPE, text=True,
                                  stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
        time.sleep(1.0)  # SMART's run_sim.py: the server listens before the robots connect
        client = subprocess.Popen([argos, "-c", str(cfg)], cwd=tmp, env=argos_env(args),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                  start_new_session=True)  # fmt: skip
        try:
            out, _ = server.communicate(timeout=args.timeout)
        except subprocess.TimeoutExpired:
            return f"no result within {args.timeout:g} s (argos exit {client.poll()})"
        finally:
            _stop(client)
            _stop(server)
        summary = parse_server_output(out)
        if summary is None:
            return f"no result (server exit {server.returncode})"
        return float(summary[AET_KEY])


def ours(plan_file: Path, inst, robot: RobotModel, profile: str) -> float:
    """This package's AET (s) for the same plan file."""
    res = execute(read_plan(plan_file), inst, robot, profile=profile)
    return res.aet if res.status == "completed" else float("nan")


def shared_plans(shared: Path, max_robots: int, only: str = "") -> list[tuple[Path, str, str, int]]:
    """``(plan file, map, scenario number, robots)`` of the shared plans, sorted.

    Only files with at most ``max_robots`` robots whose name contains ``only``.
    """
    out = []
    for path in sorted((shared / "smart-plans").glob("*.paths.txt")):
        m = PLAN_NAME.match(path.name)
        if m and int(m.group(3)) <= max_robots and only in path.name:
            out.append((path, m.group(1), m.group(2), int(m.group(3))))
    return out


def pbs_plans(args, shared: Path, folder: Path) -> list[tuple[Path, str, str, int, str]]:
    """PBS plans of this package (standard and rotation), written as plan files."""
    from mapf_gym.planners import get

    out = []
    mv = shared / "movingai"
    for scen in args.pbs_scens:
        scen_file = mv / "scens" / f"{args.pbs_map}-random-{scen}.scen"
        inst = load_instance(mv / "maps" / f"{args.pbs_map}.map", scen_file, args.pbs_agents)
        for model in ("standard", "rotation"):
            res = get("pbs").solve(inst, model=model, time_limit=args.pbs_time_limit, seed=0)
            if res.plan is None:
                print(f"# PBS {model} found no plan for scen {scen}: {res.status}")
                continue
            path = folder / f"{args.pbs_map}-random-{scen}-{args.pbs_agents}-pbs-{model}.paths.txt"
            write_plan(res.plan, path, drop_headings=True)
            out.append((path, args.pbs_map, str(scen), args.pbs_agents, model))
    return out


def compare(args, build, shared: Path, item, robots) -> list[dict]:
    """Rows for one plan file: SMART and both profiles, per robot parameter set."""
    path, map_name, scen, agents = item[:4]
    mv = shared / "movingai"
    scen_file = mv / "scens" / f"{map_name}-random-{scen}.scen"
    inst = load_instance(mv / "maps" / f"{map_name}.map", scen_file, agents)
    rows = []
    if (np.asarray(inst.starts) == np.asarray(inst.goals)).all(axis=1).any():
        print(f"# {path.name}: skipped, a robot starts on its goal (SMART waits for ever)")
        return rows
    for name in robots:
        robot = RobotModel.preset(name)
        smart = "not run (--ours-only)"
        if build is not None:
            smart = run_smart(build, args, path, inst, map_name, scen_file, robot)
        row = {"plan": path.name, "model": item[4] if len(item) > 4 else "lns", "robot": name,
               "smart": smart if isinstance(smart, float) else None,
               "ideal": ours(path, inst, robot, "ideal"),
               "testbed": ours(path, inst, robot, "testbed")}  # fmt: skip
        if not isinstance(smart, float):
            row["smart_error"] = smart
        rows.append(row)
        print_row(row)
    return rows


def print_row(row: dict) -> None:
    """One line of the comparison table."""
    smart = row["smart"]
    if smart is None:
        rt = row["testbed"] / row["ideal"]
        print(f"{row['plan']:<52} {row['robot']:<8} {'-':>9} {row['ideal']:9.2f} {'-':>7} "
              f"{row['testbed']:9.2f} {'-':>7}  testbed/ideal {rt:.3f}  SMART: "
              f"{row['smart_error']}")  # fmt: skip
        return
    ri, rt = row["ideal"] / smart, row["testbed"] / smart
    print(f"{row['plan']:<52} {row['robot']:<8} {smart:9.2f} {row['ideal']:9.2f} {ri:7.3f} "
          f"{row['testbed']:9.2f} {rt:7.3f}", flush=True)  # fmt: skip


def model_ratios(rows: list[dict]) -> dict[tuple[str, str], float]:
    """Rotation AET / standard AET on the PBS plans, per robot set and executor (printed).

    Returns:
        ``{(robot, executor): mean ratio}`` over the instances solved on both models, for
        ``executor`` in ``smart``, ``ideal``, ``testbed`` (where there are figures).
    """
    out = {}
    for robot in sorted({r["robot"] for r in rows}):
        by = {(r["plan"].rsplit("-pbs-", 1)[0], r["model"]): r for r in rows if r["robot"] == robot}
        pairs = [(by[k, "rotation"], by[k, "standard"]) for k, m in by if m == "standard"
                 and (k, "rotation") in by]  # fmt: skip
        for key in ("smart", "ideal", "testbed"):
            ratios = [a[key] / b[key] for a, b in pairs if a[key] and b[key]]
            if ratios:
                out[robot, key] = float(np.mean(ratios))
                print(f"model ratio rotation/standard, {robot} robot, {key:<8}: "
                      f"{out[robot, key]:.3f} over {len(ratios)} instances")  # fmt: skip
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; 0 also when skipped for want of a SMART build."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--smart", default=None, help="SMART checkout with its build/ folder")
    ap.add_argument("--argos", default=None, help="ARGoS3 install prefix (default: PATH)")
    ap.add_argument("--shared", default=None, help="shared data folder")
    ap.add_argument("--max-robots", type=int, default=100)
    ap.add_argument("--only", default="", help="only shared plans whose name contains this")
    ap.add_argument(
        "--robots", nargs="+", default=["stated", "testbed"], choices=["stated", "testbed"]
    )
    ap.add_argument("--pbs-map", default="random-64-64-10")
    ap.add_argument("--pbs-agents", type=int, default=50)
    ap.add_argument("--pbs-scens", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--pbs-time-limit", type=float, default=60.0)
    ap.add_argument("--no-pbs", action="store_true", help="only the shared plans")
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds per SMART run")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    ap.add_argument("--ours-only", action="store_true", help="no SMART: this package only")
    args = ap.parse_args(argv)
    build = None if args.ours_only else smart_build(args)
    if build is None and not args.ours_only:
        return 0
    shared = shared_dir(args.shared)
    print(f"{'plan':<52} {'robot':<8} {'SMART':>9} {'ideal':>9} {'/SMART':>7} "
          f"{'testbed':>9} {'/SMART':>7}")  # fmt: skip
    rows: list[dict] = []
    with tempfile.TemporaryDirectory(prefix="vs_smart_plans_") as folder:
        items = [] if args.no_pbs else pbs_plans(args, shared, Path(folder))
        for item in [*shared_plans(shared, args.max_robots, args.only), *items]:
            rows += compare(args, build, shared, item, args.robots)
    model_ratios([r for r in rows if r["model"] != "lns"])
    for key in ("ideal", "testbed"):
        ratios = [r[key] / r["smart"] for r in rows if r["smart"]]
        if ratios:
            print(f"{key}/SMART per plan: min {min(ratios):.3f}, max {max(ratios):.3f} "
                  f"over {len(ratios)} runs")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
