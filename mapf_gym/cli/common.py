"""Helpers shared by the CLI subcommands: JSON output, errors, checked arguments.

Exit codes of every ``mapf-gym`` command: :data:`EXIT_OK` (0) on success,
:data:`EXIT_INVALID` (1) for an invalid plan or a failed run (no solution, planner timeout,
ADG cycle, execution that stalled or timed out), :data:`EXIT_BAD_INPUT` (2) for bad input
(malformed or missing files, missing benchmark data, bad options) and for output errors
(stdout full or closed, a failed ``--out`` write), :data:`EXIT_PIPE` (141) when the reader
of a stdout pipe closed it early (``mapf-gym ... | head``) and :data:`EXIT_INTERRUPTED`
(130) after Ctrl-C.

This module imports nothing heavy (numba kernels, planners, the executor) at import time,
so ``mapf-gym --help`` stays fast.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

from mapf_gym.cli.output import say, write_stdout
from mapf_gym.errors import (
    ADGCycleError,
    ConfigError,
    DataFormatError,
    DataNotFoundError,
    ExecutionError,
    Interrupted,
    InvalidPlanError,
    MAPFGymError,
    NoSolutionError,
    OutputError,
    PlanFormatError,
    PlannerTimeoutError,
)

if TYPE_CHECKING:
    from mapf_gym.maps.instance import Instance
    from mapf_gym.plan.types import Plan

#: Exit codes: 0 success, 1 an invalid plan or a failed run, 2 bad input (file, format, args),
#: 141 (128 + SIGPIPE) when stdout was closed by its reader.
EXIT_OK, EXIT_INVALID, EXIT_BAD_INPUT, EXIT_PIPE = 0, 1, 2, 141
#: Exit code of a run interrupted by Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130
#: Errors that mean "the plan or the run failed" (exit 1); every other error is bad input.
FAILURES: tuple[type[MAPFGymError], ...] = (
    InvalidPlanError,
    NoSolutionError,
    PlannerTimeoutError,
    ADGCycleError,
    ExecutionError,
)


class UsageError(ConfigError):
    """A command line that argparse refused (unknown option, bad value, missing argument).

    Attributes:
        prog: the (sub)command at fault (``"mapf-gym execute"``).
        usage: its usage text.
    """

    def __init__(self, message: str, prog: str = "mapf-gym", usage: str = ""):
        self.prog = prog
        self.usage = usage
        super().__init__(message)


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that raises :class:`UsageError` instead of exiting on bad input.

    So ``main`` reports argument errors like every other :class:`ConfigError` (exit code 2,
    one JSON object with ``--json``); sub-parsers inherit the class.
    """

    def error(self, message: str) -> None:  # type: ignore[override]
        """Raise :class:`UsageError` naming the program and the argument at fault."""
        raise UsageError(message, self.prog, self.format_usage())


#: Largest value of a real-valued option (seconds, rates, standard deviations): 1e9, about 32
#: years in seconds. Larger finite numbers overflow later (a deadline in expansions, a speed
#: factor), so they are refused where they are parsed.
MAX_REAL = 1e9
#: Largest seed (a 64-bit signed integer) and largest count (robots, agents).
MAX_SEED, MAX_COUNT = 2**63 - 1, 2**31 - 1


def _number_type(
    kind: type, low: float, inclusive: bool, name: str, high: float
) -> Callable[[str], int | float]:
    """An argparse ``type``: parse ``kind``; a finite value ``>= low`` (or ``>``), ``<= high``."""
    what = "an integer" if kind is int else "a finite number"
    shown = f"{high:g}" if kind is float or high < 1e6 else f"2**{int(high).bit_length()} - 1"
    bound = f"{'>=' if inclusive else '>'} {low:g} and <= {shown}"

    def parse(text: str) -> int | float:
        try:
            value = kind(text)
        except (TypeError, ValueError, OverflowError):
            value = None
        ok = value is not None and math.isfinite(value) and value <= high
        if not ok or value < low or (value == low and not inclusive):
            raise argparse.ArgumentTypeError(f"must be {what} {bound}, got {text!r}")
        return value

    parse.__name__ = parse.__qualname__ = name
    parse.__doc__ = f"Parse {what} {bound} (argparse type; NaN and infinities are refused)."
    return parse


#: argparse types: finite numbers in range; a bad value is a usage error naming the option.
non_negative_float = _number_type(float, 0.0, True, "non_negative_float", MAX_REAL)
positive_float = _number_type(float, 0.0, False, "positive_float", MAX_REAL)
non_negative_int = _number_type(int, 0, True, "non_negative_int", MAX_SEED)
positive_int = _number_type(int, 1, True, "positive_int", MAX_COUNT)
non_negative_count = _number_type(int, 0, True, "non_negative_count", MAX_COUNT)


def format_number(value: float) -> str:
    """A number for text output: whole numbers as integers, others (and huge ones) in ``%g``.

    >>> format_number(3.0), format_number(2.5), format_number(1e300)
    ('3', '2.5', '1e+300')
    """
    x = float(value)
    if x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    return f"{x:.6g}"


#: Replay options and the file suffixes their content needs (the data is written as named).
REPLAY_SUFFIXES = {"--gif": (".gif",), "--html": (".html", ".htm")}


def check_output_path(path: Path | None, option: str) -> None:
    """Fail early when ``path`` cannot be written, before any long computation.

    Args:
        path: the file an option asks to write, or ``None`` (nothing to check).
        option: the option name used in the message (``"--gif"``).

    Raises:
        ConfigError: if ``path`` is a directory, its folder does not exist, or the folder
            (or an existing file) is not writable; for a replay option (``--gif``,
            ``--html``), if the name's suffix is not of the data written (see
            :data:`REPLAY_SUFFIXES`); the message names option and path.
    """
    if path is None:
        return
    folder = path.parent if str(path.parent) else Path(".")
    if path.is_dir():
        raise ConfigError(f"{option} {path}: is a directory, expected a file name")
    if not folder.is_dir():
        raise ConfigError(f"{option} {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {path}: folder {folder} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise ConfigError(f"{option} {path}: file exists and is not writable")
    wanted = REPLAY_SUFFIXES.get(option)
    if wanted is not None and path.suffix.lower() not in wanted:
        raise ConfigError(
            f"{option} {path}: {option} writes {wanted[0][1:].upper()} data, so the file name "
            f"must end in {' or '.join(wanted)} (got {path.suffix or 'no suffix'!r})"
        )


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--json``: print one JSON object on stdout instead of text."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    import numpy as np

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
    """Print ``result`` as one JSON object when ``--json`` was given, else ``text``.

    Raises:
        OutputError: if stdout is closed or cannot be written (see
            :func:`~mapf_gym.cli.output.write_stdout`); ``BrokenPipeError`` for a closed pipe.
    """
    if getattr(args, "json", False):
        write_stdout(json.dumps(to_jsonable(result)))
    else:
        write_stdout(text)


def exit_code(exc: MAPFGymError) -> int:
    """The exit code of an error: 1 for a failed plan or run, 130 for an interrupt, else 2.

    2 covers bad input and output errors (stdout full or closed, an output file that failed).

    >>> exit_code(NoSolutionError("no plan")), exit_code(ConfigError("bad"))
    (1, 2)
    >>> exit_code(Interrupted("interrupted")), exit_code(OutputError("stdout is closed"))
    (130, 2)
    """
    if isinstance(exc, Interrupted):
        return EXIT_INTERRUPTED
    return EXIT_INVALID if isinstance(exc, FAILURES) else EXIT_BAD_INPUT


def report_error(exc: MAPFGymError, as_json: bool) -> int:
    """Print an error without a traceback and return its exit code (see :func:`exit_code`).

    With ``as_json`` one JSON object goes to stdout: ``error`` (class name), ``message``, and
    ``file``/``line`` for format errors, ``errors`` for invalid plans, ``robots``/``actions``
    for ADG cycles (no object when stdout itself failed: an :class:`OutputError` on
    ``stdout``). The message always goes to stderr too, as one line; a usage error adds a
    hint to ``--help``.
    """
    if as_json and not (isinstance(exc, OutputError) and exc.target == "stdout"):
        payload: dict[str, Any] = {"error": type(exc).__name__, "message": str(exc)}
        if isinstance(exc, DataFormatError):
            payload.update(file=exc.path, line=exc.line)
        if isinstance(exc, InvalidPlanError):
            payload["errors"] = exc.errors
        for key in ("robots", "actions"):
            if hasattr(exc, key):
                payload[key] = getattr(exc, key)
        try:
            write_stdout(json.dumps(to_jsonable(payload)))
        except OutputError as failed:
            say(f"mapf-gym: error: {failed}")
    if isinstance(exc, UsageError):  # one line, as argparse words it, plus where to look
        say(f"{exc.prog}: error: {exc} (see '{exc.prog} --help')")
    elif isinstance(exc, Interrupted):
        say(f"mapf-gym: {exc}")
    else:
        say(f"mapf-gym: error: {exc}")
    return exit_code(exc)


def add_plan_input_args(parser: argparse.ArgumentParser) -> None:
    """Add the arguments naming a plan file and the instance it solves.

    ``--map`` (file or benchmark name), ``--scen`` (file or short name, default
    ``random-1``), ``--plan``, ``--agents`` (default: the plan's robot count), ``--format``
    (alias ``--plan-format``), ``--order``, ``--model`` and ``--data-dir``.
    """
    from mapf_gym.plan import FORMATS, MODELS

    parser.add_argument("--map", required=True, help="a .map file or a benchmark name")
    parser.add_argument(
        "--scen", default=None, help="a .scen file or a short name like random-1 (default)"
    )
    parser.add_argument("--plan", required=True, type=Path, help="the plan file")
    parser.add_argument(
        "--agents",
        type=non_negative_count,
        default=None,
        help="robots of the scenario (default: the plan's)",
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


class PlanInput(NamedTuple):
    """A plan file read from the command line and the instance it solves.

    Attributes:
        plan: the plan.
        instance: the instance from ``--map``/``--scen``/``--agents``.
        format: the plan file's format (given by ``--format`` or detected).
    """

    plan: Plan
    instance: Instance
    format: str


def load_plan_and_instance(args: argparse.Namespace) -> PlanInput:
    """Read ``args.plan`` and resolve the instance it solves (see :func:`add_plan_input_args`).

    The plan file is read once. Benchmark data is never replaced by a random instance: a plan
    checked against another instance would be reported wrong.

    Raises:
        ConfigError: for a negative ``--agents``; format errors name file and line.
        DataNotFoundError: if the map or scenario is missing; the message tells how to get it.
    """
    from mapf_gym.maps.resolve import resolve_instance
    from mapf_gym.plan.io import detect_format, parse_plan
    from mapf_gym.textio import read_text

    if args.agents is not None and args.agents < 0:
        raise ConfigError(f"--agents must be >= 0, got {args.agents}")
    text = read_text(args.plan, PlanFormatError)
    fmt = args.format or detect_format(text, args.plan)
    plan = parse_plan(text, fmt, args.order, args.model, path=args.plan)
    agents = plan.num_robots if args.agents is None else args.agents
    try:
        instance = resolve_instance(args.map, args.scen, agents, args.data_dir, allow_random=False)
    except DataNotFoundError as exc:
        raise DataNotFoundError(with_data_dir_hint(exc)) from None
    return PlanInput(plan, instance, fmt)


def with_data_dir_hint(exc: DataNotFoundError) -> str:
    """The message of ``exc``, plus the ``--data-dir`` option when it says how to get data."""
    text = str(exc)
    if "mapf-gym data fetch" in text and "--data-dir" not in text:
        text += ", or pass --data-dir DIR"
    return text
