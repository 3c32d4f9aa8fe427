"""Read and write plan files in the formats of common MAPF planners, plus lossless JSON.

Formats (``format=`` names; :func:`detect_format` tells them apart):

* ``timed``: MAPF-LNS / SMART visualiser, one line per agent, agent ``i`` on line ``i``::

      Agent 0:(143,57,0)->(142,57,1)->(142,57,3)->

  Tuples ``(x, y, t)`` (``order="xy"``, the default) or ``(y, x, t)`` (``order="yx"``).
  A jump in ``t`` within one cell is a wait. A ``t`` written with a decimal point or an
  exponent (``2.0``, ``1.5``) makes the plan continuous (``model="kinodynamic"``, seconds).
* ``untimed``: PBS, CBSH2-RTC, MAPF-LNS2 (``savePaths`` / ``writePathsToFile``): one tuple
  per timestep, ``Agent 0: (r,c)->(r,c)->``. Those planners print
  ``(getRowCoordinate, getColCoordinate)``, i.e. ``(y, x)``: the default order is ``yx``.
* ``lacam``: LaCAM / LaCAM3 ``make_log`` and pypibt ``save_configs_for_visualizer``: optional
  ``key=value`` header lines up to a ``solution=`` line, then one line per timestep
  ``t:(x,y),(x,y),...,`` with one tuple per agent (both print ``(x, y)``: default ``xy``).
  Every agent is padded to the makespan there; the padding (repeats of an agent's final cell
  at the end) is removed on reading, since robots stay on their final cell anyway.
* ``json``: everything (model, headings, continuous times, metadata); round-trips exactly.

Times are timesteps, or seconds for kinodynamic plans. Cells are always returned as (x, y).
Writing (:func:`format_plan`, :func:`write_plan`) lives in :mod:`mapf_gym.plan.io_write`
and is re-exported here.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

import numpy as np

from mapf_gym.errors import PlanFormatError
from mapf_gym.plan.formats import DEFAULT_ORDER, FORMATS, ORDERS, PathLike, check_choice
from mapf_gym.plan.io_json import MAX_CELL, parse_json_plan
from mapf_gym.plan.io_write import format_plan, write_plan
from mapf_gym.plan.types import MODELS, Plan, RobotPath
from mapf_gym.textio import read_text

_A = re.ASCII
_INT = r"[-+]?\d+"
_NUM = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_AGENT = re.compile(r"\s*Agent\s+(\d{1,9})\s*:", _A)
_STEP = re.compile(r"\s*(\d{1,9})\s*:", _A)
_HEADER = re.compile(r"\s*([A-Za-z_][\w.\-]*)\s*=(.*)", _A)
_ANY_TUPLE = re.compile(r"\(([^()]*)\)?")
_DIGITS = str.maketrans("", "", "0123456789")


@dataclass(frozen=True)
class _Spec:
    """How the tuples of one text format look."""

    fields: tuple[str, ...]  # regex per field
    sep: str  # separator between tuples (a trailing one is allowed)
    what: str  # human-readable tuple shape, for messages

    def __post_init__(self) -> None:
        tup = r"\(\s*" + r"\s*,\s*".join(f"(?:{f})" for f in self.fields) + r"\s*\)"
        sep = re.escape(self.sep)
        object.__setattr__(self, "body", re.compile(rf"\s*(?:{tup}\s*{sep}\s*)*(?:{tup}\s*)?", _A))
        object.__setattr__(self, "one", re.compile(rf"\s*{tup}\s*(?:{sep})?", _A))
        unit = "(" + "," * (len(self.fields) - 1) + ")"
        object.__setattr__(self, "unit", unit)

    def fast_ok(self, body: str) -> bool:
        """Whether ``body`` is plain digits in the exact tuple skeleton (no spaces, signs)."""
        skel = body.translate(_DIGITS)
        n = skel.count("(")
        full = (self.unit + self.sep) * n
        return skel == full or skel == full[: len(full) - len(self.sep)]


_SPECS = {
    "timed": _Spec((_INT, _INT, _NUM), "->", "(x,y,t)"),
    "untimed": _Spec((_INT, _INT), "->", "(x,y)"),
    "lacam": _Spec((_INT, _INT), ",", "(x,y)"),
}


def _bad_tuple(body: str, spec: _Spec, col0: int, path: PathLike | None, line: int) -> None:
    """Raise a :class:`PlanFormatError` pointing at the first malformed tuple of ``body``."""
    pos = 0
    while (m := spec.one.match(body, pos)) is not None:
        pos = m.end()
        if not m.group(0).endswith(spec.sep):  # a tuple without a separator must end the line
            break
    rest = body[pos:].lstrip()
    found = rest[:30] or "end of line"
    hint = ""
    if (t := _ANY_TUPLE.match(rest)) is not None and t.group(1).count(",") + 1 != len(spec.fields):
        hint = f" (a {t.group(1).count(',') + 1}-field tuple: is this another plan format?)"
    raise PlanFormatError(
        f"expected {spec.what} tuples separated by {spec.sep!r}, found {found!r} at column "
        f"{col0 + pos + 1}{hint}",
        path,
        line,
    )


def _numbers(
    bodies: list[str], cols: list[int], lines: list[int], spec: _Spec, path: PathLike | None
) -> tuple[np.ndarray, list[int]]:
    """Check every body and return all numbers ``[tuples, fields]`` and tuples per body."""
    for body, col, line in zip(bodies, cols, lines):
        if not spec.fast_ok(body) and spec.body.fullmatch(body) is None:
            _bad_tuple(body, spec, col, path, line)
    counts = [b.count("(") for b in bodies]
    text = " ".join(bodies).replace(spec.sep, " ").translate(str.maketrans("(),", "   "))
    tokens = text.split()
    if len(tokens) != sum(counts) * len(spec.fields):  # an empty field slipped the fast check
        for body, col, line in zip(bodies, cols, lines):
            if spec.body.fullmatch(body) is None:
                _bad_tuple(body, spec, col, path, line)
        raise PlanFormatError("malformed tuples", path)  # pragma: no cover - defensive
    return np.array(tokens, dtype=np.float64).reshape(-1, len(spec.fields)), counts


def _cells(vals: np.ndarray, order: str, path: PathLike | None, line: int | None) -> np.ndarray:
    if len(vals) and np.abs(vals).max() >= MAX_CELL:
        raise PlanFormatError(f"cell coordinate beyond +-{MAX_CELL}", path, line)
    cells = vals.astype(np.int64)
    return cells[:, ::-1] if order == "yx" else cells


def _parse_agents(
    text: str, fmt: str, order: str, path: PathLike | None
) -> tuple[list[RobotPath], bool]:
    """Parse ``timed`` / ``untimed`` text; returns the paths and whether times are fractional."""
    spec = _SPECS[fmt]
    bodies, cols, lines = [], [], []
    for no, raw in enumerate(text.split("\n"), 1):
        if not raw.strip():
            continue
        m = _AGENT.match(raw)
        if m is None:
            raise PlanFormatError(
                f"expected a line 'Agent {len(bodies)}:...', found {raw.strip()[:40]!r}", path, no
            )
        if int(m.group(1)) != len(bodies):
            raise PlanFormatError(
                f"found agent {int(m.group(1))} where agent {len(bodies)} was expected (agents "
                "must be listed in order 0, 1, 2, ... each once)",
                path,
                no,
            )
        if "(" not in raw[m.end() :]:
            raise PlanFormatError(f"agent {len(bodies)} has no waypoints", path, no)
        bodies.append(raw[m.end() :].rstrip())
        cols.append(m.end())
        lines.append(no)
    if not bodies:
        raise PlanFormatError("no 'Agent i:' lines: the plan is empty", path)
    vals, counts = _numbers(bodies, cols, lines, spec, path)
    fractional = fmt == "timed" and any(c in b for b in bodies for c in ".eE")
    out, start = [], 0
    for n, line in zip(counts, lines):
        v = vals[start : start + n]
        start += n
        if fmt == "timed" and not np.all(np.isfinite(v[:, 2])):
            raise PlanFormatError("time out of range", path, line)
        times = v[:, 2] if fmt == "timed" else np.arange(n, dtype=np.float64)
        out.append(RobotPath(_cells(v[:, :2], order, path, line), times))
    return out, fractional


def _parse_lacam(text: str, order: str, path: PathLike | None) -> tuple[list[RobotPath], dict]:
    """Parse LaCAM / pypibt text; returns the paths and the header as metadata."""
    header: dict[str, str] = {}
    notes: list[str] = []
    bodies, cols, lines = [], [], []
    in_solution = False
    for no, raw in enumerate(text.split("\n"), 1):
        if not raw.strip():
            continue
        m = _STEP.match(raw)
        if m is not None:
            in_solution = True
            if int(m.group(1)) != len(bodies):
                raise PlanFormatError(
                    f"found timestep {int(m.group(1))} where {len(bodies)} was expected "
                    "(timesteps must be listed in order 0, 1, 2, ...)",
                    path,
                    no,
                )
            bodies.append(raw[m.end() :].rstrip())
            cols.append(m.end())
            lines.append(no)
            continue
        if in_solution:
            raise PlanFormatError(
                f"expected a line 't:(x,y),...', found {raw.strip()[:40]!r}", path, no
            )
        h = _HEADER.match(raw)
        if h is None:
            notes.append(raw.strip())
        elif h.group(1) == "solution":
            if h.group(2).strip():
                raise PlanFormatError("'solution=' must stand alone on its line", path, no)
            in_solution = True
        else:
            header[h.group(1)] = h.group(2).strip()
    meta: dict = {"lacam_header": header} | ({"lacam_notes": notes} if notes else {})
    if not bodies:
        said = " (the file says solved=0)" if header.get("solved") == "0" else ""
        raise PlanFormatError(f"no solution lines 't:(x,y),...'{said}", path)
    vals, counts = _numbers(bodies, cols, lines, _SPECS["lacam"], path)
    n = counts[0]
    for c, line in zip(counts, lines):
        if c != counts[0] or c == 0:
            raise PlanFormatError(f"{c} agents on this timestep, {n} on timestep 0", path, line)
    if "agents" in header and header["agents"] != str(n):
        raise PlanFormatError(f"header says agents={header['agents']}, solution has {n}", path)
    cells = _cells(vals, order, path, None).reshape(len(bodies), n, 2)
    away = np.any(cells != cells[-1], axis=2)  # [T, N]
    last = np.where(away.any(axis=0), len(bodies) - 1 - np.argmax(away[::-1], axis=0), -1)
    return [RobotPath(cells[: last[i] + 2, i], np.arange(last[i] + 2)) for i in range(n)], meta


def detect_format(text: str, path: PathLike | None = None) -> str:
    """Tell the format of plan text from its first non-blank line.

    Text starting with ``{``, or from a file whose name ends in ``.json``, is ``json`` (so a
    malformed JSON file gets the JSON parser's error with line and column).

    Raises:
        PlanFormatError: if the text looks like none of :data:`FORMATS`.

    >>> detect_format("Agent 0: (3,4)->(3,5)->")
    'untimed'
    """
    text = text.removeprefix("\ufeff")
    first = re.search(r"\S", text)
    if first is None:
        raise PlanFormatError("empty plan file", path)
    if text[first.start()] == "{" or (path is not None and _is_json_name(path)):
        return "json"
    start = first.start()
    end = text.find("\n", start)
    line, no = text[start : len(text) if end < 0 else end], text.count("\n", 0, start) + 1
    if (m := _AGENT.match(line)) is not None:
        t = _ANY_TUPLE.search(text, start + m.end())
        fields = None if t is None else t.group(1).count(",") + 1
        if fields in (None, 3):  # no tuple at all: let the parser name the empty agent
            return "timed"
        if fields == 2:
            return "untimed"
        raise PlanFormatError(f"{fields}-field tuples: neither (x,y,t) nor (x,y)", path, no)
    if _STEP.match(line) or _HEADER.match(line):
        return "lacam"
    raise PlanFormatError(
        "unknown plan format: expected 'Agent i:...', 't:(x,y),...', 'key=value' or JSON, "
        f"found {line.strip()[:40]!r}",
        path,
        no,
    )


def _is_json_name(path: PathLike) -> bool:
    return os.fspath(path).lower().endswith(".json")


def parse_plan(
    text: str,
    format: str | None = None,
    order: str | None = None,
    model: str | None = None,
    path: PathLike | None = None,
) -> Plan:
    r"""Parse plan text.

    Args:
        text: the file's content.
        format: one of :data:`FORMATS`, or ``None`` to detect it.
        order: ``"xy"`` or ``"yx"``: the order of the two cell coordinates in the tuples
            (``None``: the format's default, see :data:`DEFAULT_ORDER`; JSON is always xy).
        model: force the plan's model (one of :data:`~mapf_gym.plan.types.MODELS`);
            ``None``: from the file (JSON), ``kinodynamic`` for timed plans with fractional
            times, else ``unknown``.
        path: file name used in error messages.

    Raises:
        PlanFormatError: on malformed text, naming file, line and column or agent.
        ConfigError: on an unknown ``format``, ``order`` or ``model``.

    >>> plan = parse_plan("Agent 0:(1,2,0)->(2,2,1)->\nAgent 1:(0,0,0)->")
    >>> plan.paths[0].cells.tolist(), plan.soc
    ([[1, 2], [2, 2]], 1.0)
    """
    check_choice("format", format, FORMATS)
    check_choice("order", order, ORDERS)
    check_choice("model", model, MODELS)
    text = text.removeprefix("\ufeff")
    fmt = format or detect_format(text, path)
    order = order or DEFAULT_ORDER[fmt]
    meta: dict = {"format": fmt, "order": order}
    if path is not None:
        meta["source"] = str(path)
    if fmt == "json":
        plan = parse_json_plan(text, path)
        return plan if model is None else Plan(plan.paths, model, plan.metadata)
    if fmt == "lacam":
        paths, extra = _parse_lacam(text, order, path)
        return Plan(tuple(paths), model or "unknown", meta | extra)
    paths, fractional = _parse_agents(text, fmt, order, path)
    return Plan(tuple(paths), model or ("kinodynamic" if fractional else "unknown"), meta)


def read_plan(
    path: PathLike, format: str | None = None, order: str | None = None, model: str | None = None
) -> Plan:
    """Read a plan file (see :func:`parse_plan` for the arguments)."""
    return parse_plan(read_text(path, PlanFormatError), format, order, model, path)


__all__ = [
    "DEFAULT_ORDER",
    "FORMATS",
    "detect_format",
    "format_plan",
    "parse_plan",
    "read_plan",
    "write_plan",
]
