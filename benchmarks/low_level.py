"""Grid low levels: SIPP (``grid_sipp.py``) against the space-time A* (``search.py``).

Both run in the same process on the same inputs; every figure is printed with the ratio
SIPP / A* measured in this run (times are wall-clock, so on a shared machine read the ratios,
not the absolute times). Parts (``--parts``):

* ``calls``: time (least of ``--repeat`` runs) and expansions per low-level call on four
  workloads per map, model and k: ``free`` (robots alone, an empty table), ``pp``
  (prioritized planning in one seeded random order: each robot against every earlier robot's
  reserved path), ``cbs`` (one robot under a few random vertex-range constraints near its
  shortest path, with the other robots' shortest paths in the soft table, as CBS calls it)
  and ``wait`` (the robot's goal is busy for ``--wait`` steps, then free);
* ``pp``: ``pp-restarts`` (``--restarts`` seeded orders, PP alone fails often with many
  robots) with many robots, per low level;
* ``cbs``: the largest number of agents CBS solves within ``--time-limit`` (first k of
  ``<map>-random-1.scen``, steps of ``--step`` from ``--start``), per low level, for the
  models and k given.

Examples::

    python benchmarks/low_level.py --parts calls pp                # a few minutes
    python benchmarks/low_level.py --parts cbs --models rotation --k 0 --start 40 \\
        --maps warehouse-10-20-10-2-1 --time-limit 60
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from planners import data_dir  # noqa: E402  (benchmarks/planners.py)

from mapf_gym.maps import load_instance  # noqa: E402
from mapf_gym.planners import get  # noqa: E402
from mapf_gym.planners.models import get_model  # noqa: E402
from mapf_gym.planners.pp import plan_in_order  # noqa: E402
from mapf_gym.planners.search import GridSolver  # noqa: E402

LOW = ("astar", "sipp")


def load(args, map_name: str, n: int):
    """First ``n`` agents of ``<map>-random-1.scen``."""
    folder = data_dir(args.data)
    scen = folder / "scens" / f"{map_name}-random-1.scen"
    return load_instance(folder / "maps" / f"{map_name}.map", scen, n)


def _solvers(inst, k: int, headings: int) -> dict[str, GridSolver]:
    out = {ll: GridSolver(inst, k=k, headings=headings, low_level=ll) for ll in LOW}
    for solver in out.values():  # BFS tables outside the timings
        for i in range(inst.num_robots):
            solver.distances.get(solver.goal_cell(i))
    return out


def _timed(solver: GridSolver, calls, repeat: int) -> tuple[float, int, int]:
    """Least seconds over ``repeat`` runs of ``calls(solver)``, its expansions and calls."""
    best = float("inf")
    for _ in range(repeat):
        e0, c0 = solver.expanded, solver.calls
        t0 = time.perf_counter()
        calls(solver)
        best = min(best, time.perf_counter() - t0)
    return best, solver.expanded - e0, solver.calls - c0


def _free_calls(inst, robots: int):
    """Each robot alone (an empty table: what ``"auto"`` gives the A*)."""

    def run(solver):
        table = solver.new_table()
        for i in range(robots):
            solver.plan(i, table)

    return run


def _pp_calls(order):
    def run(solver):
        plan_in_order(solver, order, len(order), time.perf_counter() + 600)

    return run


def _cbs_calls(inst, seed: int, robots: int, cons: int):
    """Each of ``robots`` robots under ``cons`` random constraints, others in the soft table."""

    def run(solver):
        rng = np.random.default_rng(seed)
        free = solver.new_table()
        base = [solver.plan(i, free).path for i in range(inst.num_robots)]
        table = solver.new_table()
        for p in base:
            table.soft_reserve(p)
        for i in rng.choice(inst.num_robots, robots, replace=False).tolist():
            table.soft_release(base[i])
            picks = rng.integers(0, len(base[i]), cons)
            added = [(int(base[i].cells[t]), int(t), int(t) + int(solver.k)) for t in picks]
            for c, t0, t1 in added:
                table.add_vertex(c, t0, t1)
            solver.plan(i, table)
            for c, t0, t1 in added:
                table.remove_vertex(c, t0, t1)
            table.soft_reserve(base[i])

    return run


def _wait_calls(inst, wait: int, robots: int):
    def run(solver):
        table = solver.new_table()
        for i in range(robots):
            table.add_vertex(solver.goal_cell(i), 0, wait)
            solver.plan(i, table)
            table.remove_vertex(solver.goal_cell(i), 0, wait)

    return run


def _configs(args):
    """Every ``(map, model, k)`` asked for."""
    return itertools.product(args.maps, args.models, args.k)


def part_calls(args) -> None:
    """Per-call time and expansions of each workload, SIPP / A* ratios."""
    print(f"calls: time per low-level call (ms) and expansions; load {os.getloadavg()[0]:.1f}")
    for map_name, model, k in _configs(args):
        inst = load(args, map_name, args.pp_agents)
        order = np.random.default_rng(args.seed).permutation(inst.num_robots)
        solvers = _solvers(inst, k, 4 if model == "rotation" else 1)
        work = {
            "free": _free_calls(inst, 50),
            "pp": _pp_calls(order),
            "cbs": _cbs_calls(inst, args.seed, 50, 4),
            "wait": _wait_calls(inst, args.wait, 50),
        }
        for name, calls in work.items():
            got = {ll: _timed(s, calls, args.repeat) for ll, s in solvers.items()}
            _print_calls(map_name, model, k, name, got)


def _print_calls(map_name, model, k, name, got) -> None:
    (ta, ea, ca), (ts, es, cs) = got["astar"], got["sipp"]
    print(
        f"  {map_name:24s} {model:9s} k={k} {name:5s} calls {ca:4d}: "
        f"A* {1e3 * ta / ca:8.3f} ms {ea // ca:7d} exp | SIPP {1e3 * ts / cs:8.3f} ms "
        f"{es // cs:7d} exp | time {ts / ta:5.2f}x, expansions {es / max(ea, 1):5.2f}x",
        flush=True,
    )


def part_pp(args) -> None:
    """``pp-restarts`` (a fixed number of runs) with many robots, per low level."""
    print(f"pp: pp-restarts runtime, load {os.getloadavg()[0]:.1f}")
    for map_name, model, k in _configs(args):
        inst = load(args, map_name, args.pp_agents)
        res = {
            ll: get("pp-restarts", low_level=ll, max_restarts=args.restarts).solve(
                inst, model=model, k=k, time_limit=args.time_limit, seed=args.seed
            )
            for ll in LOW
        }
        a, s = res["astar"], res["sipp"]
        print(
            f"  {map_name:24s} {model:9s} k={k} agents {inst.num_robots}: "
            f"A* {a.status} {a.runtime:6.2f} s soc {a.soc} | SIPP {s.status} "
            f"{s.runtime:6.2f} s soc {s.soc} | time {s.runtime / a.runtime:5.2f}x",
            flush=True,
        )


def part_cbs(args) -> None:
    """Largest agent count CBS solves in the time limit, per low level."""
    print(f"cbs: largest k solved in {args.time_limit} s, load {os.getloadavg()[0]:.1f}")
    for map_name, model, k in _configs(args):
        for ll in args.cbs_low:  # MDD, conflict and pair-search kernels: load them
            get("cbs", low_level=ll).solve(load(args, map_name, 8), model=model, k=k)
        best = {ll: _sweep(args, map_name, model, k, ll) for ll in args.cbs_low}
        line = "  ".join(f"{ll} {n} ({t:.1f} s)" for ll, (n, t) in best.items())
        print(f"  {map_name:24s} {model:9s} k={k} largest solved: {line}", flush=True)


def _sweep(args, map_name, model, k, low_level) -> tuple[int, float]:
    best, best_t, n = 0, 0.0, args.start
    while n <= args.max_agents:
        inst = load(args, map_name, n)
        res = get("cbs", low_level=low_level).solve(
            inst, model=model, k=k, time_limit=args.time_limit
        )
        st = res.stats
        print(
            f"    {map_name:24s} {model:9s} k={k} {low_level:5s} agents {n:4d}: "
            f"{res.status:8s} {res.runtime:6.2f} s soc {res.soc} nodes "
            f"{st['high_level_nodes']} calls {st['low_level_calls']} exp {st['expanded']} "
            f"load {os.getloadavg()[0]:.1f}",
            flush=True,
        )
        if res.status != "solved":
            break
        best, best_t = n, res.runtime
        n += args.step
    return best, best_t


def main(argv: list[str] | None = None) -> int:
    """Run the chosen parts; prints one line per measurement."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--data", default=None, help="movingai folder (maps/, scens/)")
    p.add_argument("--parts", nargs="+", default=["calls", "pp"], choices=["calls", "pp", "cbs"])
    p.add_argument("--maps", nargs="+", default=["random-64-64-10", "warehouse-10-20-10-2-1"])
    p.add_argument("--models", nargs="+", default=["standard", "rotation"])
    p.add_argument("--k", nargs="+", type=int, default=[0, 2])
    p.add_argument("--pp-agents", type=int, default=400, help="robots of the pp workloads")
    p.add_argument("--wait", type=int, default=300, help="steps the goal is busy ('wait')")
    p.add_argument("--time-limit", type=float, default=60.0)
    p.add_argument("--start", type=int, default=40)
    p.add_argument("--step", type=int, default=10)
    p.add_argument("--max-agents", type=int, default=300)
    p.add_argument("--cbs-low", nargs="+", default=list(LOW), choices=["astar", "sipp", "auto"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--restarts", type=int, default=3, help="pp: PP runs per low level")
    p.add_argument("--repeat", type=int, default=3, help="calls: least time of this many runs")
    args = p.parse_args(argv)
    for model in args.models:  # compile / load every kernel before any clock starts
        get_model(model).warm_up()
    parts = {"calls": part_calls, "pp": part_pp, "cbs": part_cbs}
    for name in args.parts:
        parts[name](args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
