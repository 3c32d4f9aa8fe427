"""Write plans as text in the formats of common MAPF planners, or as lossless JSON.

The formats are those :mod:`mapf_gym.plan.io` reads (see there); every file written here
reads back unchanged with the same ``format`` and ``order``. Times are timesteps, or seconds
for kinodynamic plans.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mapf_gym.errors import ConfigError, OutputError
from mapf_gym.plan.formats import DEFAULT_ORDER, FORMATS, ORDERS, PathLike, check_choice
from mapf_gym.plan.io_json import format_json_plan
from mapf_gym.plan.types import Plan, RobotPath


def _dense(path: RobotPath, end: int, i: int, fmt: str) -> np.ndarray:
    """Cells ``[end + 1, 2]`` of a grid path at timesteps ``0..end`` (waits filled in)."""
    t = path.times
    if t[0] != 0 or np.any(np.diff(t) <= 0) or np.any(t != np.round(t)):
        raise ConfigError(
            f"cannot write robot {i} as {fmt}: its times must be whole timesteps increasing from 0"
        )
    idx = np.searchsorted(t, np.arange(end + 1), side="right") - 1
    return path.cells[idx]


def _tuples(cells: np.ndarray, order: str) -> list[str]:
    cols = cells[:, ::-1] if order == "yx" else cells
    return [f"({a},{b})" for a, b in cols.tolist()]


def _time_text(plan: Plan) -> list[list[str]]:
    out = []
    for i, p in enumerate(plan.paths):
        if not np.all(np.isfinite(p.times)):
            raise ConfigError(f"cannot write robot {i}: its times are not finite")
        if plan.continuous:
            out.append([repr(float(t)) for t in p.times.tolist()])
        elif np.all(p.times == np.round(p.times)):
            out.append([str(int(t)) for t in p.times.tolist()])
        else:
            raise ConfigError(f"robot {i}: fractional times in a {plan.model} plan")
    return out


def format_plan(
    plan: Plan, format: str = "timed", order: str | None = None, *, drop_headings: bool = False
) -> str:
    """The text of ``plan`` in one of :data:`FORMATS`.

    Args:
        plan: the plan.
        format: the format to write.
        order: ``"xy"`` or ``"yx"`` (``None``: the format's default, see
            :data:`DEFAULT_ORDER`, so that :func:`parse_plan` reads it back unchanged).
        drop_headings: allow writing a plan with headings in a text format (they are lost);
            without it that raises, since only ``json`` stores headings.

    Raises:
        ConfigError: when the format cannot hold the plan (headings; fractional times in
            ``untimed`` / ``lacam``; no robots in a text format; non-JSON metadata).

    >>> print(format_plan(Plan.from_cell_paths([[(1, 2), (2, 2)]]), "untimed"), end="")
    Agent 0: (2,1)->(2,2)->
    """
    check_choice("format", format, FORMATS)
    check_choice("order", order, ORDERS)
    if format == "json":
        return format_json_plan(plan)
    order = order or DEFAULT_ORDER[format]
    if plan.num_robots == 0:
        raise ConfigError(f"a plan with no robots cannot be written as {format}; use json")
    if not drop_headings and any(p.headings is not None for p in plan.paths):
        raise ConfigError(f"{format} files cannot hold headings: use json, or drop_headings=True")
    if format == "timed":
        times = _time_text(plan)
        lines = []
        for i, (p, ts) in enumerate(zip(plan.paths, times)):
            cols = p.cells[:, ::-1] if order == "yx" else p.cells
            body = "->".join(f"({a},{b},{t})" for (a, b), t in zip(cols.tolist(), ts))
            lines.append(f"Agent {i}:{body}->")
        return "\n".join(lines) + "\n"
    if plan.continuous:
        raise ConfigError(
            f"{format} files hold timesteps only; a {plan.model} plan needs timed or json"
        )
    if format == "untimed":
        out = [
            f"Agent {i}: " + "->".join(_tuples(_dense(p, int(p.end_time), i, format), order)) + "->"
            for i, p in enumerate(plan.paths)
        ]
        return "\n".join(out) + "\n"
    end = int(max(p.end_time for p in plan.paths))
    configs = np.stack([_dense(p, end, i, format) for i, p in enumerate(plan.paths)], axis=1)
    header = {
        "agents": plan.num_robots,
        "map_file": str(plan.metadata.get("map_file", "")).replace("\n", " "),
        "solver": str(plan.metadata.get("planner", "mapf-gym")).replace("\n", " "),
        "solved": 1,
        "soc": int(plan.soc),
        "makespan": int(plan.makespan),
        "starts": ",".join(_tuples(configs[0], order)) + ",",
        "goals": ",".join(_tuples(configs[-1], order)) + ",",
    }
    out = [f"{k}={v}" for k, v in header.items()] + ["solution="]
    out += [f"{t}:" + ",".join(_tuples(c, order)) + "," for t, c in enumerate(configs)]
    return "\n".join(out) + "\n"


def write_plan(
    plan: Plan,
    path: PathLike,
    format: str | None = None,
    order: str | None = None,
    *,
    drop_headings: bool = False,
) -> None:
    """Write a plan file; ``format=None`` picks ``json`` for a ``.json`` suffix, else ``timed``.

    See :func:`format_plan` for the other arguments.

    Raises:
        OutputError: if the file cannot be written (naming it and why).
    """
    fmt = format or ("json" if Path(path).suffix.lower() == ".json" else "timed")
    text = format_plan(plan, fmt, order, drop_headings=drop_headings)
    try:
        Path(path).write_text(text, encoding="utf-8")
    except OSError as exc:  # an output error, not a format error of the plan
        reason = exc.strerror or exc
        raise OutputError(f"cannot write plan file {path}: {reason}", path) from None
