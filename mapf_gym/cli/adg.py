"""``mapf-gym adg``: build the Action Dependency Graph of a plan file and print its features.

``mapf-gym adg --map M [--scen S] --plan P [--agents N] [--no-split] [--validate]
[--format F] [--order xy|yx] [--model MODEL] [--json]``

Exit code 0 on success, 1 when the plan is invalid or its ADG has a cycle, 2 when a file is
malformed or missing.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mapf_gym.adg import build_adg
from mapf_gym.adg.features import FEATURES
from mapf_gym.cli.common import EXIT_INVALID, EXIT_OK, add_json_flag, emit
from mapf_gym.errors import ADGCycleError, ConfigError
from mapf_gym.maps.benchmarks import resolve_instance
from mapf_gym.plan import FORMATS, MODELS, check_plan, read_plan


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``adg`` subcommand."""
    parser = subparsers.add_parser(
        "adg",
        help="build a plan's Action Dependency Graph and print its features",
        description=(
            "Turn a plan into the Action Dependency Graph that execution follows and print "
            "its features (sum of costs, edges, conflict pairs, critical path, ...). Exit "
            "code 0 = built, 1 = invalid plan or dependency cycle, 2 = malformed input."
        ),
    )
    parser.add_argument("--map", required=True, help="a .map file or a benchmark name")
    parser.add_argument(
        "--scen", default=None, help="a .scen file or a short name like random-1 (default)"
    )
    parser.add_argument("--plan", required=True, type=Path, help="the plan file")
    parser.add_argument(
        "--agents", type=int, default=None, help="robots of the scenario (default: the plan's)"
    )
    parser.add_argument(
        "--no-split",
        dest="split_moves",
        action="store_false",
        help="keep whole-cell moves (default: split each move at the edge midpoint)",
    )
    parser.add_argument(
        "--validate", action="store_true", help="validate the plan fully before building"
    )
    parser.add_argument("--format", choices=FORMATS, default=None, help="plan file format")
    parser.add_argument(
        "--order", choices=("xy", "yx"), default=None, help="coordinate order in the plan file"
    )
    parser.add_argument("--model", choices=MODELS, default=None, help="override the plan's model")
    parser.add_argument("--data-dir", type=Path, default=None, help="benchmark data folder")
    parser.add_argument("--seed", type=int, default=None, help="seed of generated substitutes")
    add_json_flag(parser)
    parser.set_defaults(func=run)


def _text(result: dict) -> str:
    lines = [
        f"plan: {result['plan']} (model {result['model']})",
        f"instance: {result['instance']}",
        f"split moves: {'yes' if result['split_moves'] else 'no'}",
        f"build time: {result['build_seconds'] * 1000:.1f} ms",
    ]
    width = max(len(k) for k in FEATURES)
    for key in FEATURES:
        value = result[key]
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        lines.append(f"{key:<{width}}  {shown}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Build the ADG and print its features; returns the exit code."""
    if args.agents is not None and args.agents < 0:
        raise ConfigError(f"--agents must be >= 0, got {args.agents}")
    plan = read_plan(args.plan, args.format, args.order, args.model)
    agents = plan.num_robots if args.agents is None else args.agents
    instance = resolve_instance(args.map, args.scen, agents, args.data_dir, args.seed)
    if args.validate:
        check_plan(plan, instance)
    start = time.perf_counter()
    try:
        adg = build_adg(plan, instance, split_moves=args.split_moves)
    except ADGCycleError as exc:
        if args.json:
            print(
                json.dumps(
                    {
                        "error": "ADGCycleError",
                        "message": str(exc),
                        "robots": getattr(exc, "robots", []),
                        "actions": getattr(exc, "actions", []),
                    }
                )
            )
        print(f"mapf-gym: error: {exc}", file=sys.stderr)
        return EXIT_INVALID
    seconds = time.perf_counter() - start
    result = {
        "plan": str(args.plan),
        "instance": instance.name,
        "model": plan.model,
        "split_moves": adg.split_moves,
        "build_seconds": seconds,
        **adg.features(),
    }
    emit(args, result, _text(result))
    return EXIT_OK
