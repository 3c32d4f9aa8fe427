"""``mapf-gym run``: plan an instance, execute the plan, report AET and write a replay.

With no arguments it plans the first 100 robots of the ``warehouse`` benchmark's
``random-1`` scenario with the default planner (PP on the standard model), executes the plan
on simulated robots, prints AET and the ADG features and writes ``mapf-gym-run.html``.
When the benchmark data is missing, ``run`` (which plans its own instance) uses a generated
map and, without its scenario, a random instance drawn from ``--seed``, with a warning.

The replay paths are checked before planning. Exit code 0 when every robot finished, 1 when
the planner found no plan (or timed out) or the run stalled or timed out, 2 for bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mapf_gym.cli.common import add_json_flag, positive_float, positive_int
from mapf_gym.cli.execute import add_execution_args, execute_and_report, prepare_execution
from mapf_gym.cli.robot_args import robot_from_args
from mapf_gym.errors import NoSolutionError, PlannerTimeoutError

DEFAULT_MAP, DEFAULT_SCEN, DEFAULT_AGENTS = "warehouse", "random-1", 100
DEFAULT_PLANNER, DEFAULT_MODEL = "pp", "standard"
DEFAULT_REPLAY = Path("mapf-gym-run.html")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``run`` subcommand."""
    parser = subparsers.add_parser(
        "run",
        help="plan, execute and replay an instance (default: 100 robots on warehouse)",
        description="Plan an instance, execute the plan on simulated robots driven by its "
        "ADG, print AET and the ADG features, and write a replay. Exit code 0 = every robot "
        "finished, 1 = no plan found or a run that stalled or timed out, 2 = bad input.",
    )
    parser.add_argument(
        "--map",
        default=DEFAULT_MAP,
        help=f"a .map file or benchmark map name (default {DEFAULT_MAP})",
    )
    parser.add_argument(
        "--scen", default=DEFAULT_SCEN, help=f"a .scen file or short name (default {DEFAULT_SCEN})"
    )
    parser.add_argument(
        "--agents",
        type=positive_int,
        default=DEFAULT_AGENTS,
        help=f"number of robots, >= 1 (default {DEFAULT_AGENTS})",
    )
    parser.add_argument(
        "--planner", default=DEFAULT_PLANNER, help=f"planner name (default {DEFAULT_PLANNER})"
    )
    parser.add_argument(
        "--model",
        default=DEFAULT_MODEL,
        help=f"MAPF model: standard, rotation or kinodynamic (default {DEFAULT_MODEL})",
    )
    parser.add_argument(
        "--time-limit",
        type=positive_float,
        default=60.0,
        help="planner time limit, seconds (default 60)",
    )
    parser.add_argument("--data-dir", type=Path, default=None, help="benchmark data folder")
    parser.add_argument(
        "--no-replay", action="store_true", help=f"do not write the default replay {DEFAULT_REPLAY}"
    )
    add_execution_args(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from mapf_gym.maps.resolve import resolve_instance
    from mapf_gym.planners import get, get_model

    if args.gif is None and args.html is None and not args.no_replay:
        args.html = DEFAULT_REPLAY
    uncertainty = prepare_execution(args)  # replay paths and options checked before planning
    planner = get(args.planner)
    instance = resolve_instance(
        args.map, args.scen, agents=args.agents, data_dir=args.data_dir, seed=args.seed
    )
    model = get_model(args.model, robot=robot_from_args(args))  # the robot it will execute on
    result = planner.solve(instance, model=model, time_limit=args.time_limit, seed=args.seed)
    plan = result.plan
    if plan is None or result.status != "solved":
        what = f"planner {args.planner!r} ({args.model} model) found no plan for {instance.name}"
        if result.status == "timeout":
            raise PlannerTimeoutError(f"{what} within {args.time_limit:g} s (--time-limit)")
        raise NoSolutionError(f"{what}: status {result.status}")
    extra = {
        "map": instance.grid.name or str(args.map),
        "instance": instance.name,
        "robots": instance.num_robots,
        "planner": args.planner,
        "model": args.model,
        "plan_soc": plan.soc,
        "plan_makespan": plan.makespan,
        "plan_time": result.runtime,
    }
    title = f"mapf-gym run: {extra['map']}, {instance.num_robots} robots, {args.planner}"
    return execute_and_report(plan, instance, args, title, extra, uncertainty=uncertainty)
