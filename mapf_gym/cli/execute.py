"""``mapf-gym execute``: run a plan on simulated robots, driven by its ADG.

``mapf-gym execute --map M --scen S --plan P [--delay-prob P --delay-duration D] [--seed N]
[--executor adg|btpg|stpg] [--json] [--gif out.gif] [--html out.html]`` prints AET,
makespan, status, contacts and the ADG features. With ``--json`` it prints one object with
the keys ``aet``, ``makespan``,
``status`` (``completed``, ``stalled`` or ``timeout``), ``contacts``, ``wall_contacts``,
``min_separation`` (m), ``sim_time``, ``wall_time`` (s), ``finish_times`` and the ADG
features. The plan is validated first (``--no-validate`` skips that). The replay paths
(``--gif``, ``--html``) are checked before any work. Exit code 0 when every robot finished,
1 for an invalid plan or a run that stalled or timed out, 2 for bad input (malformed or
missing files, missing benchmark data, which is never replaced by a random instance, bad
options).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mapf_gym.cli.common import (
    EXIT_INVALID,
    EXIT_OK,
    add_json_flag,
    add_plan_input_args,
    check_output_path,
    emit,
    format_number,
    load_plan_and_instance,
    non_negative_float,
    non_negative_int,
    positive_float,
)
from mapf_gym.cli.robot_args import add_robot_args, robot_from_args, robot_label
from mapf_gym.errors import ConfigError

if TYPE_CHECKING:
    from mapf_gym.execution.result import ExecutionResult
    from mapf_gym.maps.grid import GridMap
    from mapf_gym.maps.instance import Instance
    from mapf_gym.plan import Plan
    from mapf_gym.sim.uncertainty import Uncertainty


def add_execution_args(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``execute`` and ``run``: robot, profile, uncertainty, seed, limits."""
    add_robot_args(parser)
    g = parser.add_argument_group("execution")
    g.add_argument(
        "--delay-prob",
        type=non_negative_float,
        default=0.0,
        metavar="P",
        help="random delays: probability per second that a robot stops (default 0)",
    )
    g.add_argument(
        "--delay-duration",
        type=non_negative_float,
        default=5.0,
        metavar="D",
        help="random delays: how long a delayed robot stops, seconds (default 5)",
    )
    g.add_argument(
        "--speed-noise",
        type=non_negative_float,
        default=0.0,
        metavar="STD",
        help="relative standard deviation of speed noise (default 0)",
    )
    g.add_argument(
        "--latency",
        type=non_negative_float,
        default=0.0,
        metavar="S",
        help="mean communication latency of releases, seconds (default 0)",
    )
    g.add_argument(
        "--latency-jitter",
        type=non_negative_float,
        default=0.0,
        metavar="S",
        help="jitter of the communication latency, seconds (default 0)",
    )
    g.add_argument("--seed", type=non_negative_int, default=0, help="random seed (default 0)")
    g.add_argument(
        "--executor",
        default="adg",
        metavar="NAME",
        help="who decides passing orders: the plan's (adg, default), first come first served "
        "on bidirectional pairs (btpg), online re-ordering on observed delays (stpg), or any "
        "executor registered with mapf_gym.execution.register_executor",
    )
    g.add_argument(
        "--stall-time",
        type=positive_float,
        default=60.0,
        metavar="S",
        help="end as 'stalled' after this long without progress (default 60 s)",
    )
    g.add_argument(
        "--max-time",
        type=positive_float,
        default=None,
        metavar="S",
        help="end as 'timeout' at this simulated time (default: from the plan)",
    )
    g.add_argument("--gif", type=Path, metavar="OUT.gif", help="write an animated GIF replay")
    g.add_argument("--html", type=Path, metavar="OUT.html", help="write an HTML replay")


def build_uncertainty(args: argparse.Namespace) -> Uncertainty | None:
    """The uncertainty model the options ask for, or ``None`` for none.

    The options are finite and >= 0 already (their argparse types check that).

    Raises:
        ConfigError: on inconsistent parameters (e.g. a latency jitter above its mean).
    """
    from mapf_gym.sim import uncertainty  # the package's module (not a doctest copy)

    return uncertainty.from_settings(
        delay_prob=args.delay_prob,
        delay_duration=args.delay_duration,
        speed_noise=args.speed_noise,
        latency=args.latency,
        latency_jitter=args.latency_jitter,
    )


def prepare_execution(args: argparse.Namespace) -> Uncertainty | None:
    """Check the execution options before any work; returns :func:`build_uncertainty`'s model.

    Raises:
        ConfigError: if ``--gif`` / ``--html`` cannot be written (naming option and path,
            see :func:`~mapf_gym.cli.common.check_output_path`) or the uncertainty options
            are inconsistent, or ``--executor`` names no registered executor.
    """
    from mapf_gym.execution.registry import get_executor

    check_output_path(args.gif, "--gif")
    check_output_path(args.html, "--html")
    try:
        get_executor(args.executor)  # the registry, not a second list of names
    except ConfigError as exc:
        raise ConfigError(f"--executor: {exc}") from None
    return build_uncertainty(args)


def write_replays(
    result: ExecutionResult, grid: GridMap, args: argparse.Namespace, title: str
) -> dict[str, str]:
    """Write the GIF / HTML replays asked for; returns ``{"gif": path, "html": path}``.

    Raises:
        ConfigError: if a file cannot be written (naming it).
    """
    out: dict[str, str] = {}
    if result.trajectory is None:
        return out
    if args.gif is not None:
        from mapf_gym.render import save_gif

        out["gif"] = str(save_gif(result.trajectory, grid, args.gif, speedup=10.0))
    if args.html is not None:
        from mapf_gym.render import save_html

        out["html"] = str(save_html(result.trajectory, grid, args.html, title=title))
    return out


def result_text(result: ExecutionResult, extra: dict[str, Any] | None = None) -> str:
    """The human-readable report: the result summary, then the ADG features."""
    lines = [result.summary()]
    if result.features:
        lines.append("ADG features:")
        width = max(len(k) for k in result.features)
        for key, value in result.features.items():
            shown = str(value)
            if isinstance(value, float):
                shown = format_number(value) if value.is_integer() else f"{value:.4g}"
            lines.append(f"  {key:<{width}}  {shown}")
    for key, value in (extra or {}).items():
        lines.append(f"{key}: {value}")
    return "\n".join(lines)


def execute_and_report(
    plan: Plan,
    instance: Instance,
    args: argparse.Namespace,
    title: str,
    extra: dict[str, Any] | None = None,
    *,
    uncertainty: Uncertainty | None,
) -> int:
    """Execute ``plan``, write replays, print the report; returns the exit code.

    ``uncertainty`` is the model :func:`prepare_execution` returned (``None`` for none).
    """
    from mapf_gym.execution import execute

    record = args.gif is not None or args.html is not None
    result = execute(
        plan,
        instance,
        robot_from_args(args),
        uncertainty,
        args.seed,
        record=record,
        stall_time=args.stall_time,
        max_time=args.max_time,
        executor=args.executor,
        profile=args.profile,
    )
    files = write_replays(result, instance.grid, args, title)
    extra = {**(extra or {}), "robot": robot_label(robot_from_args(args))}
    payload = {**extra, **result.to_dict(), **files}
    emit(args, payload, result_text(result, {**(extra or {}), **files}))
    return EXIT_OK if result.completed else EXIT_INVALID


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``execute`` subcommand."""
    parser = subparsers.add_parser(
        "execute",
        help="execute a plan on simulated robots (ADG-driven) and report AET",
        description="Execute a plan on simulated differential-drive robots, driven by its "
        "action dependency graph; print AET, makespan, status, contacts and ADG features. "
        "Exit code 0 = every robot finished, 1 = invalid plan or a run that stalled or timed "
        "out, 2 = bad input (malformed or missing files, missing benchmark data, bad options).",
    )
    add_plan_input_args(parser)
    parser.add_argument(
        "--no-validate", action="store_true", help="execute without validating the plan first"
    )
    add_execution_args(parser)
    add_json_flag(parser)
    parser.set_defaults(func=_execute)


def _execute(args: argparse.Namespace) -> int:
    from mapf_gym.plan.validate import check_plan

    uncertainty = prepare_execution(args)
    plan, instance, _ = load_plan_and_instance(args)
    if not args.no_validate:
        check_plan(plan, instance, robot=robot_from_args(args))
    extra = {"map": str(args.map), "plan": str(args.plan), "robots": plan.num_robots}
    title = f"mapf-gym execute: {args.plan.name}"
    return execute_and_report(plan, instance, args, title, extra, uncertainty=uncertainty)
