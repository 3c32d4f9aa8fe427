"""``mapf-gym adg``: build the Action Dependency Graph of a plan file and print its features.

``mapf-gym adg --map M [--scen S] --plan P [--agents N] [--no-split] [--validate]
[--format F] [--order xy|yx] [--model MODEL] [--data-dir DIR] [--json]``

Exit code 0 on success, 1 when the plan is invalid or its ADG has a cycle (with ``--json``
the error object lists the ``robots`` and ``actions`` of the cycle), 2 for bad input: a
malformed or missing file, missing benchmark data (never replaced by a random instance) or a
bad option.
"""

from __future__ import annotations

import argparse
import time

from mapf_gym.cli.common import (
    EXIT_OK,
    add_json_flag,
    add_plan_input_args,
    emit,
    load_plan_and_instance,
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``adg`` subcommand."""
    parser = subparsers.add_parser(
        "adg",
        help="build a plan's Action Dependency Graph and print its features",
        description=(
            "Turn a plan into the Action Dependency Graph that execution follows and print "
            "its features (sum of costs, edges, conflict pairs, critical path, ...). Exit "
            "code 0 = built, 1 = invalid plan or dependency cycle, 2 = bad input (malformed "
            "or missing files, missing benchmark data, bad options)."
        ),
    )
    add_plan_input_args(parser)
    parser.add_argument(
        "--no-split",
        dest="split_moves",
        action="store_false",
        help="keep whole-cell moves (default: split each move at the edge midpoint)",
    )
    parser.add_argument(
        "--validate", action="store_true", help="validate the plan fully before building"
    )
    add_json_flag(parser)
    parser.set_defaults(func=run)


def _text(result: dict, features: tuple[str, ...]) -> str:
    lines = [
        f"plan: {result['plan']} (model {result['model']})",
        f"instance: {result['instance']}",
        f"split moves: {'yes' if result['split_moves'] else 'no'}",
        f"build time: {result['build_seconds'] * 1000:.1f} ms",
    ]
    width = max(len(k) for k in features)
    for key in features:
        value = result[key]
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        lines.append(f"{key:<{width}}  {shown}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Build the ADG and print its features; returns the exit code.

    Raises:
        ADGCycleError: if the ADG has a cycle (exit code 1; it names robots and actions).
        InvalidPlanError: with ``--validate``, if the plan is invalid (exit code 1).
    """
    from mapf_gym.adg import build_adg
    from mapf_gym.adg.features import FEATURES
    from mapf_gym.plan import check_plan

    plan, instance, _ = load_plan_and_instance(args)
    if args.validate:
        check_plan(plan, instance)
    start = time.perf_counter()
    adg = build_adg(plan, instance, split_moves=args.split_moves)
    seconds = time.perf_counter() - start
    result = {
        "plan": str(args.plan),
        "instance": instance.name,
        "model": plan.model,
        "split_moves": adg.split_moves,
        "build_seconds": seconds,
        **adg.features(),
    }
    emit(args, result, _text(result, FEATURES))
    return EXIT_OK
