"""Helpers shared by the CLI subcommands: JSON output, errors, common arguments."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from mapf_gym.errors import ConfigError, DataFormatError, InvalidPlanError, MAPFGymError

if TYPE_CHECKING:
    from mapf_gym.maps.instance import Instance
    from mapf_gym.plan.types import Plan

#: Exit codes: 0 success, 1 an invalid plan or a failed run, 2 bad input (file, format, args).
EXIT_OK, EXIT_INVALID, EXIT_BAD_INPUT = 0, 1, 2


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--json``: print one JSON object on stdout instead of text."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def emit(args: argparse.Namespace, result: Mapping[str, Any], text: str) -> None:
    """Print ``result`` as one JSON object when ``--json`` was given, else ``text``."""
    if getattr(args, "json", False):
        print(json.dumps(to_jsonable(result)))
    else:
        print(text)


def report_error(exc: MAPFGymError, as_json: bool) -> int:
    """Print an error without a traceback and return its exit code."""
    code = EXIT_INVALID if isinstance(exc, InvalidPlanError) else EXIT_BAD_INPUT
    if as_json:
        payload: dict[str, Any] = {"error": type(exc).__name__, "message": str(exc)}
        if isinstance(exc, DataFormatError):
            payload.update(file=exc.path, line=exc.line)
        if isinstance(exc, InvalidPlanError):
            payload["errors"] = exc.errors
        print(json.dumps(payload))
    print(f"mapf-gym: error: {exc}", file=sys.stderr)
    return code


def add_plan_input_args(parser: argparse.ArgumentParser, *, substitute_seed: bool = True) -> None:
    """Add the arguments naming a plan file and the instance it solves.

    ``--map`` (file or benchmark name), ``--scen`` (file or short name, default
    ``random-1``), ``--plan``, ``--agents`` (default: the plan's robot count), ``--format``
    (alias ``--plan-format``), ``--order``, ``--model``, ``--data-dir`` and, unless the command
    has a ``--seed`` of its own, ``--seed`` for generated substitutes of missing data.
    """
    from mapf_gym.plan import FORMATS, MODELS

    parser.add_argument("--map", required=True, help="a .map file or a benchmark name")
    parser.add_argument(
        "--scen", default=None, help="a .scen file or a short name like random-1 (default)"
    )
    parser.add_argument("--plan", required=True, type=Path, help="the plan file")
    parser.add_argument(
        "--agents", type=int, default=None, help="robots of the scenario (default: the plan's)"
    )
    parser.add_argument(
        "--format", "--plan-format", dest="format", choices=FORMATS, default=None,
        help="plan file format (default: detected)",
    )  # fmt: skip
    parser.add_argument(
        "--order", choices=("xy", "yx"), default=None, help="coordinate order in the plan file"
    )
    parser.add_argument("--model", choices=MODELS, default=None, help="override the plan's model")
    parser.add_argument("--data-dir", type=Path, default=None, help="benchmark data folder")
    if substitute_seed:
        parser.add_argument("--seed", type=int, default=None, help="seed of generated substitutes")


def load_plan_and_instance(args: argparse.Namespace) -> tuple[Plan, Instance]:
    """Read ``args.plan`` and resolve the instance it solves (see :func:`add_plan_input_args`).

    Raises:
        ConfigError: for a negative ``--agents``; format errors name file and line.
    """
    from mapf_gym.maps.benchmarks import resolve_instance
    from mapf_gym.plan import read_plan

    if args.agents is not None and args.agents < 0:
        raise ConfigError(f"--agents must be >= 0, got {args.agents}")
    plan = read_plan(args.plan, args.format, args.order, args.model)
    agents = plan.num_robots if args.agents is None else args.agents
    seed = getattr(args, "seed", None)
    instance = resolve_instance(args.map, args.scen, agents, args.data_dir, seed)
    return plan, instance
