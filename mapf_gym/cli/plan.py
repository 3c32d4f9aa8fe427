"""``mapf-gym plan``: run a planner on a map and scenario.

``mapf-gym plan --map M [--scen S] [--agents N] [--planner pbs] [--model rotation] [--k 1]
[--time-limit 60] [--seed N] [--option KEY=VALUE ...] [--out FILE] [--json] [--quiet]``

``--map`` / ``--scen`` are files or benchmark names (see ``mapf_gym.maps.benchmarks``).
``--out`` writes the plan: ``.json`` keeps everything (headings, continuous times); any other
suffix writes the ``Agent i:(x,y,t)->`` text format (headings are dropped there). A progress
line goes to stderr (elapsed time; best sum of costs for anytime planners) unless ``--quiet``.
``--out`` is checked before planning. Exit code 0 when solved, 1 when not solved (timeout,
infeasible, failed), 2 for bad input.
"""

from __future__ import annotations

import argparse
import math
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mapf_gym.cli.common import (
    EXIT_INVALID,
    EXIT_OK,
    MAX_REAL,
    add_json_flag,
    check_output_path,
    emit,
    format_number,
    non_negative_float,
    non_negative_int,
    positive_float,
    positive_int,
)
from mapf_gym.cli.output import say
from mapf_gym.cli.robot_args import add_robot_args, robot_from_args
from mapf_gym.errors import ConfigError

if TYPE_CHECKING:
    from mapf_gym.planners import PlanResult

#: Seconds between progress lines of a long search.
PROGRESS_EVERY = 5.0
#: Largest ``cells x k`` of a grid-model plan: the planners keep dense space-time tables
#: (about 26 bytes per cell and timestep of the k window), so this bounds them near 0.4 GB.
MAX_TABLE_ENTRIES = 2**24
#: Largest magnitude of a number given to ``-O``: integers reach compiled code as int64.
MAX_OPTION_INT = 2**62


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plan`` subcommand."""
    parser = subparsers.add_parser(
        "plan",
        help="plan paths for a map and scenario with a MAPF planner",
        description=(
            "Run a MAPF planner (PP, PP with restarts, PBS, CBS, LNS) on an instance. "
            "Exit code 0 = solved, 1 = not solved, 2 = bad input."
        ),
    )
    parser.add_argument("--map", required=True, help="a .map file or a benchmark name")
    parser.add_argument(
        "--scen", default=None, help="a .scen file or a short name like random-1 (default)"
    )
    parser.add_argument(
        "--agents", type=positive_int, default=None, help="first N robots (default all)"
    )
    parser.add_argument(
        "--planner",
        default="pbs",
        help="a registered planner: pp, pp-restarts, pbs, cbs, lns, ... (default pbs; an "
        "unknown name lists them all)",
    )
    parser.add_argument(
        "--model",
        default="standard",
        help="MAPF model: standard, rotation or kinodynamic (default standard)",
    )
    parser.add_argument(
        "--k", type=non_negative_float, default=0, help="k-robustness, >= 0 (default 0)"
    )
    parser.add_argument(
        "--time-limit", type=positive_float, default=60.0, help="seconds, > 0 (default 60)"
    )
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of the planner (default 0)"
    )
    parser.add_argument(
        "--option", "-O", action="append", default=[], metavar="KEY=VALUE",
        help="planner option, e.g. -O order=shortest (repeatable)",
    )  # fmt: skip
    parser.add_argument("--out", type=Path, default=None, help="write the plan (.json or .txt)")
    parser.add_argument("--data-dir", type=Path, default=None, help="benchmark data folder")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    add_robot_args(parser, profile=False)  # the kinodynamic model plans for this robot
    add_json_flag(parser)
    parser.set_defaults(func=run)


def parse_options(items: list[str]) -> dict[str, Any]:
    """``["order=shortest", "max_restarts=5"]`` -> ``{"order": "shortest", "max_restarts": 5}``.

    Values are read as int, float, ``true``/``false``/``none`` or else kept as strings; a
    NaN or infinite number is refused.

    >>> parse_options(["a=1", "b=0.5", "c=true", "d=x", "e=none"])
    {'a': 1, 'b': 0.5, 'c': True, 'd': 'x', 'e': None}
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"planner option {item!r} is not KEY=VALUE")
        low = text.strip().lower()
        value: Any
        if low in ("true", "false"):
            value = low == "true"
        elif low == "none":
            value = None
        else:
            value = _option_number(item, text)
        out[key.strip().replace("-", "_")] = value
    return out


def _option_number(item: str, text: str) -> Any:
    """The number ``text`` of ``-O item`` (in range), or ``text`` itself when not a number."""
    try:
        value: Any = int(text)
    except ValueError:
        value = _float_or_text(text)
    if isinstance(value, float) and not (math.isfinite(value) and abs(value) <= MAX_REAL):
        raise ConfigError(f"planner option {item!r}: the value must be finite, |x| <= 1e9")
    if isinstance(value, int) and abs(value) > MAX_OPTION_INT:
        raise ConfigError(f"planner option {item!r}: the integer must be within +-2**62")
    return value


def _float_or_text(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def _accepts(annotation: str, value: Any) -> str | None:
    """``None`` when ``value`` fits a parameter annotated ``annotation``, else what it wants."""
    if value is None:
        return None if "None" in annotation or "Any" in annotation else "a value, not none"
    kinds = [("bool", (bool,), "true or false"), ("int", (int,), "an integer"),
             ("float", (int, float), "a number"), ("str", (str,), "text")]  # fmt: skip
    for word, types, what in kinds:
        if annotation.split("|")[0].strip() == word:
            ok = isinstance(value, types) and (word == "bool" or not isinstance(value, bool))
            return None if ok else what
    return None  # sequences and others: left to the planner's own checks


def check_planner_options(name: str, options: dict[str, Any]) -> None:
    """Refuse ``-O`` options the planner does not have, or values of the wrong type.

    Raises:
        ConfigError: naming the option, what the planner expects and what was given.
    """
    import inspect

    from mapf_gym.planners import get

    params = inspect.signature(type(get(name)).__init__).parameters
    known = [p for p in params if p != "self"]
    for key, value in options.items():
        if key not in params or key == "self":
            raise ConfigError(
                f"planner {name!r} has no option {key!r}; its options: {', '.join(known) or '-'}"
            )
        want = _accepts(str(params[key].annotation), value)
        if want is not None:
            raise ConfigError(f"-O {key}={value!r}: planner {name!r} expects {want} for {key!r}")


def check_k(k: float, instance: Any, model: str) -> None:
    """Refuse a grid-model ``k`` larger than the instance can use (exit code 2).

    A ``k`` beyond the map's free cells asks that no two robots ever share a cell unless one
    waits longer than a walk over every free cell; and the planners' space-time tables hold
    ``cells x k`` entries. So ``k`` must not exceed ``min(free cells, MAX_TABLE_ENTRIES //
    cells)``; that is checked before any table is allocated.

    Raises:
        ConfigError: naming the limit and why.
    """
    if model not in ("standard", "rotation"):
        return  # continuous time: k is a margin in seconds, no table grows with it
    grid = instance.grid
    cells, free = grid.width * grid.height, int(grid.free.sum())
    limit = min(free, MAX_TABLE_ENTRIES // max(cells, 1))
    if k > limit:
        raise ConfigError(
            f"--k {format_number(k)} is more than the planners can use on {grid.name or 'the map'}"
            f" ({grid.width}x{grid.height}, {free} free cells): use --k <= {limit} (k is bounded"
            f" by the free cells and by {MAX_TABLE_ENTRIES:,} cells x timesteps of tables)"
        )


class _Progress:
    """Prints ``[planner] elapsed s, best soc`` to stderr every few seconds and on improvements."""

    def __init__(self, name: str, enabled: bool):
        self.name = name
        self.enabled = enabled
        self.start = time.perf_counter()
        self.best: float | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def line(self, note: str = "") -> None:
        if not self.enabled:
            return
        best = "-" if self.best is None else f"{self.best:g}"
        elapsed = time.perf_counter() - self.start
        say(f"[{self.name}] {elapsed:7.1f} s  best soc {best}{note}")

    def improved(self, result: PlanResult) -> None:
        self.best = result.soc
        self.line("  (improved)")

    def _loop(self) -> None:
        while not self._stop.wait(PROGRESS_EVERY):
            self.line()

    def __enter__(self) -> _Progress:
        if self.enabled:
            self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()


def run(args: argparse.Namespace) -> int:
    """Run the ``plan`` subcommand; returns the exit code."""
    from mapf_gym.maps.resolve import resolve_instance
    from mapf_gym.plan import validate
    from mapf_gym.plan.io import write_plan
    from mapf_gym.planners import get, get_model

    if args.model in ("standard", "rotation") and not float(args.k).is_integer():
        raise ConfigError(f"--k must be a whole number of timesteps for {args.model}")
    k = int(args.k) if float(args.k).is_integer() else float(args.k)
    check_output_path(args.out, "--out")
    options = parse_options(args.option)
    check_planner_options(args.planner, options)
    planner = get(args.planner, **options)
    instance = resolve_instance(args.map, args.scen, args.agents, args.data_dir)
    check_k(k, instance, args.model)
    with _Progress(args.planner, not args.quiet) as progress:
        result = planner.solve(
            instance, model=get_model(args.model, k, robot_from_args(args)),
            time_limit=args.time_limit, seed=args.seed,
            callback=progress.improved,
        )  # fmt: skip
    out = result.to_dict()
    out.update(agents=instance.num_robots, instance=instance.name, out=None, valid=None)
    if result.plan is not None:
        out["valid"] = validate(result.plan, instance, k=k).valid
        if args.out is not None:
            write_plan(result.plan, args.out, drop_headings=True)  # names the file on failure
            out["out"] = str(args.out)
    emit(args, out, _text(out))
    return EXIT_OK if result.solved and out["valid"] else EXIT_INVALID


def _text(out: dict[str, Any]) -> str:
    lines = [
        f"instance: {out['instance']} ({out['agents']} robots)",
        f"planner: {out['planner']}, model {out['model']}, k {out['k']}, seed {out['seed']}",
        f"status: {out['status']}",
        f"runtime: {out['runtime']:.3f} s",
    ]
    if out["soc"] is not None:
        lines += [f"sum of costs: {out['soc']:g}", f"makespan: {out['makespan']:g}"]
        lines.append(f"valid: {'yes' if out['valid'] else 'NO'}")
    if out["out"]:
        lines.append(f"plan written to {out['out']}")
    shown = ("low_level_calls", "expanded", "high_level_nodes", "restarts")
    stats = ", ".join(f"{key} {out[key]}" for key in shown if key in out)
    if stats:
        lines.append(f"stats: {stats}")
    return "\n".join(lines)
