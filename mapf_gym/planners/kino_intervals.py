"""Continuous-time occupancy of the kinodynamic model: paths, reservation table, conflicts.

Occupancy rule (the one :func:`mapf_gym.plan.validate` applies to continuous plans): a robot
holds a cell from the time it leaves the previous cell's centre until it reaches the next
cell's centre; it holds its start cell from ``-inf`` and its goal until ``+inf`` (robots stay
at their goal). With the 1 m cells and 0.35 m robots of the default :class:`RobotModel` two
robots that never hold one cell at the same time never touch. A safety margin ``k`` (seconds)
widens every reserved interval by ``k`` on both sides: two robots' intervals in one cell must
then be at least ``k`` apart.

* :class:`KinoPath` - a single-agent path (timed waypoints) with its occupancy intervals;
* :class:`KinoTable` - the reservation table the SIPP low level reads (``reserve`` /
  ``release`` of other robots' paths), kept as merged, sorted blocked intervals per cell;
* :func:`find_kino_conflicts` and :class:`KinoConflictIndex` - interval conflicts.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numba as nb
import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.planners.stop import check_deadline


@dataclass(frozen=True, eq=False)
class KinoPath:
    """A kinodynamic single-agent path: timed stationary and pass-through waypoints.

    Attributes:
        cells: int64 ``[T]`` flat cells ``y * width + x`` of the waypoints.
        headings: int64 ``[T]`` headings (0 N, 1 E, 2 S, 3 W).
        times: float64 ``[T]`` strictly increasing times (s), ``times[0] = 0``.
        occ_cell, occ_start, occ_end: the occupancy intervals (see the module docstring), one
            per run of equal cells; the first starts at ``-inf``, the last ends at ``+inf``.
    """

    cells: np.ndarray
    headings: np.ndarray
    times: np.ndarray
    occ_cell: np.ndarray = field(init=False, repr=False)
    occ_start: np.ndarray = field(init=False, repr=False)
    occ_end: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        c = np.asarray(self.cells, dtype=np.int64)
        t = np.asarray(self.times, dtype=np.float64)
        change = np.flatnonzero(c[1:] != c[:-1]) + 1
        first = np.concatenate([[0], change])
        last = np.concatenate([change - 1, [len(c) - 1]])
        object.__setattr__(self, "cells", c)
        object.__setattr__(self, "headings", np.asarray(self.headings, dtype=np.int64))
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "occ_cell", c[first])
        object.__setattr__(self, "occ_start", np.concatenate([[-np.inf], t[last[:-1]]]))
        object.__setattr__(self, "occ_end", np.concatenate([t[first[1:]], [np.inf]]))

    @property
    def cost(self) -> float:
        """Arrival time (s) at the final cell (0 for a robot that never leaves it)."""
        return float(self.occ_end[-2]) if len(self.occ_cell) > 1 else 0.0

    @property
    def goal(self) -> int:
        """Final cell."""
        return int(self.cells[-1])

    def __len__(self) -> int:
        return len(self.cells)


def _inflate(start: np.ndarray, end: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
    return start - k, end + k  # -inf / +inf stay infinite


@nb.njit(cache=True)
def _merge(cell, start, end, num_cells):  # pragma: no cover - compiled
    """Merge intervals sorted by (cell, start) into disjoint ones; CSR offsets per cell."""
    n = cell.shape[0]
    ms = np.empty(n, np.float64)
    me = np.empty(n, np.float64)
    mc = np.empty(n, np.int64)
    m = 0
    for i in range(n):
        if m > 0 and mc[m - 1] == cell[i] and start[i] <= me[m - 1]:
            if end[i] > me[m - 1]:
                me[m - 1] = end[i]
        else:
            mc[m] = cell[i]
            ms[m] = start[i]
            me[m] = end[i]
            m += 1
    offsets = np.zeros(num_cells + 1, np.int64)
    for i in range(m):
        offsets[mc[i] + 1] += 1
    for c in range(num_cells):
        offsets[c + 1] += offsets[c]
    return offsets, ms[:m].copy(), me[:m].copy()


class KinoTable:
    """Reserved paths of other robots as blocked time intervals per cell.

    Args:
        num_cells: cells of the map (``width * height``).
        k: safety margin (s, ``>= 0``) added on both sides of every reserved interval.

    >>> table = KinoTable(4)
    >>> p = KinoPath([0, 1], [1, 1], [0.0, 3.25])
    >>> table.reserve(p)
    >>> table.blocked_intervals(1)
    [(0.0, inf)]
    >>> table.release(p); table.blocked_intervals(1)
    []
    """

    def __init__(self, num_cells: int, k: float = 0.0):
        if not (k >= 0 and np.isfinite(k)):
            raise ConfigError(f"k must be a finite number of seconds >= 0, got {k}")
        self.num_cells = int(num_cells)
        self.k = float(k)
        self._paths: dict[int, list] = {}  # id(path) -> [path, count]
        self._soft: dict[int, list] = {}  # the conflict-avoidance paths, likewise
        self._blocks: list[tuple[int, float, float]] = []  # raw (cell, start, end) entries
        self._csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._soft_csr: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @staticmethod
    def _add(store: dict[int, list], path: KinoPath) -> None:
        entry = store.get(id(path))
        if entry is None:
            store[id(path)] = [path, 1]
        else:
            entry[1] += 1

    @staticmethod
    def _remove(store: dict[int, list], path: KinoPath) -> None:
        entry = store.get(id(path))
        if entry is None:
            raise ValueError("released a path that was never reserved")
        entry[1] -= 1
        if entry[1] == 0:
            del store[id(path)]

    def reserve(self, path: KinoPath) -> None:
        """Block a robot's path (every occupancy interval, widened by ``k``; goal forever)."""
        self._add(self._paths, path)
        self._csr = None

    def release(self, path: KinoPath) -> None:
        """Undo one :meth:`reserve` of the same path object.

        Raises:
            ValueError: if the path is not reserved.
        """
        self._remove(self._paths, path)
        self._csr = None

    def block(self, cell: int, start: float, end: float) -> None:
        """Forbid ``cell`` during the open interval ``(start, end)`` s (not widened by ``k``).

        What a CBS constraint says to the robot it binds: its occupancy of ``cell`` may touch
        the interval's ends but not overlap it.
        """
        if not start < end:
            raise ConfigError(f"blocked interval ({start}, {end}) s of cell {cell} is empty")
        self._blocks.append((int(cell), float(start), float(end)))
        self._csr = None

    def soft_reserve(self, path: KinoPath) -> None:
        """Count a path in the conflict-avoidance table (tie-breaking only, never blocking)."""
        self._add(self._soft, path)
        self._soft_csr = None

    def soft_release(self, path: KinoPath) -> None:
        """Undo one :meth:`soft_reserve` of the same path object."""
        self._remove(self._soft, path)
        self._soft_csr = None

    @property
    def num_soft(self) -> int:
        """Number of soft-reserved paths (with multiplicity)."""
        return sum(count for _, count in self._soft.values())

    @property
    def num_reserved(self) -> int:
        """Number of reserved paths (with multiplicity)."""
        return sum(count for _, count in self._paths.values())

    def csr(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Merged blocked intervals: ``(offsets [cells + 1], starts [M], ends [M])``.

        Cell ``c``'s blocked intervals are ``starts/ends[offsets[c]:offsets[c + 1]]``, sorted
        and disjoint; its safe intervals are the closed gaps between them.
        """
        if self._csr is None:
            cell, start, end = self._intervals(self._paths)
            if self._blocks:
                bc, bs, be = (np.array(col) for col in zip(*self._blocks))
                cell, start, end = (np.concatenate(x) for x in ((cell, bc), (start, bs), (end, be)))
                order = np.lexsort((start, cell))
                cell, start, end = cell[order], start[order], end[order]
            self._csr = _merge(cell, start, end, self.num_cells)
        return self._csr

    def soft_csr(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Soft intervals as :meth:`csr`, but one per path (sorted by start, not merged)."""
        if self._soft_csr is None:
            cell, start, end = self._intervals(self._soft)
            offsets = np.zeros(self.num_cells + 1, np.int64)
            np.add.at(offsets, cell + 1, 1)
            self._soft_csr = (np.cumsum(offsets), start, end)
        return self._soft_csr

    def _intervals(self, store: dict[int, list]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every stored path's widened intervals ``(cell, start, end)``, sorted by both."""
        paths = [p for p, _ in store.values()]
        if not paths:
            empty = np.zeros(0, np.float64)
            return np.zeros(0, np.int64), empty, empty
        cell = np.concatenate([p.occ_cell for p in paths])
        start = np.concatenate([p.occ_start for p in paths])
        end = np.concatenate([p.occ_end for p in paths])
        start, end = _inflate(start, end, self.k)
        order = np.lexsort((start, cell))
        return cell[order], start[order], end[order]

    def blocked_intervals(self, cell: int) -> list[tuple[float, float]]:
        """Blocked (open) intervals of ``cell``, sorted, as ``(start, end)`` seconds."""
        off, st, en = self.csr()
        lo, hi = int(off[cell]), int(off[cell + 1])
        return [(float(a), float(b)) for a, b in zip(st[lo:hi], en[lo:hi])]

    def safe_intervals(self, cell: int) -> list[tuple[float, float]]:
        """Safe (closed) intervals of ``cell``: the gaps between blocked ones, seconds."""
        out, prev = [], -np.inf
        for a, b in self.blocked_intervals(cell):
            if a > prev:
                out.append((prev, a))
            prev = b
        if prev < np.inf:
            out.append((prev, np.inf))
        return out


@dataclass(frozen=True)
class KinoConflict:
    """Two robots holding one cell at overlapping times (within the margin ``k``).

    Attributes:
        kind: always ``"interval"``.
        a: robot whose interval starts first.
        b: the other robot.
        cell: the shared flat cell.
        interval_a: ``(start, end)`` of ``a``'s occupancy (s).
        interval_b: ``(start, end)`` of ``b``'s occupancy (s).
    """

    kind: str
    a: int
    b: int
    cell: int
    interval_a: tuple[float, float]
    interval_b: tuple[float, float]

    @property
    def time(self) -> float:
        """Start of the overlap (s, ``>= 0``): conflicts are ordered by it."""
        return max(self.interval_b[0], 0.0)


@nb.njit(cache=True)
def _scan(agent, cell, start, end, k, first_only):  # pragma: no cover - compiled
    """Pairs of intervals (sorted by cell, start) of different agents closer than ``k``."""
    n = cell.shape[0]
    out = np.empty((16, 2), np.int64)
    m = 0
    best = np.inf
    for i in range(n):
        for j in range(i + 1, n):
            if cell[j] != cell[i] or start[j] >= end[i] + k:
                break
            if agent[j] == agent[i]:
                continue
            t = start[j] if start[j] > 0 else 0.0
            if first_only:
                if t < best:
                    best = t
                    out[0, 0] = i
                    out[0, 1] = j
                    m = 1
                continue
            if m == out.shape[0]:
                grown = np.empty((2 * m, 2), np.int64)
                grown[:m] = out
                out = grown
            out[m, 0] = i
            out[m, 1] = j
            m += 1
    return out[:m]


def find_kino_conflicts(
    paths: Sequence[KinoPath | None], k: float = 0.0, first_only: bool = False
) -> list[KinoConflict]:
    """Interval conflicts between kinodynamic paths (robot ``i`` = ``paths[i]``), earliest first.

    Two robots conflict when they hold one cell at times less than ``k`` seconds apart (the
    rule of :func:`mapf_gym.plan.validate`). ``None`` paths are skipped.
    """
    rows = [(i, p) for i, p in enumerate(paths) if p is not None]
    if len(rows) < 2:
        return []
    agent = np.concatenate([np.full(len(p.occ_cell), i, np.int64) for i, p in rows])
    cell = np.concatenate([p.occ_cell for _, p in rows])
    start = np.concatenate([p.occ_start for _, p in rows])
    end = np.concatenate([p.occ_end for _, p in rows])
    order = np.lexsort((start, cell))
    agent, cell, start, end = agent[order], cell[order], start[order], end[order]
    pairs = _scan(agent, cell, start, end, float(k), bool(first_only))
    found = [
        KinoConflict("interval", int(agent[i]), int(agent[j]), int(cell[i]),
                     (float(start[i]), float(end[i])), (float(start[j]), float(end[j])))
        for i, j in pairs.tolist()
    ]  # fmt: skip
    found.sort(key=lambda c: (c.time, c.a, c.b))
    return found[:1] if first_only else found


class KinoConflictIndex:
    """Per-cell index of the current paths: "which robots does robot ``i`` conflict with".

    Offers the interface PBS and LNS use (see :meth:`MAPFModel.conflict_index`).

    Args:
        num_agents: robots.
        k: safety margin (s).
    """

    def __init__(self, num_agents: int, k: float = 0.0):
        self.k = float(k)
        self.paths: list[KinoPath | None] = [None] * num_agents
        self._cells: dict[int, dict[int, list[tuple[float, float]]]] = {}

    def update(self, agent: int, path: KinoPath | None) -> None:
        """Replace robot ``agent``'s path (``None`` removes it)."""
        old = self.paths[agent]
        if old is path:
            return
        if old is not None:
            for c in set(old.occ_cell.tolist()):
                self._cells[c].pop(agent, None)
        self.paths[agent] = path
        if path is not None:
            for c, s, e in zip(path.occ_cell.tolist(), path.occ_start.tolist(),
                               path.occ_end.tolist()):  # fmt: skip
                self._cells.setdefault(c, {}).setdefault(agent, []).append((s, e))

    def sync(self, paths: Sequence[KinoPath | None]) -> None:
        """Update every robot whose path object changed."""
        for i, p in enumerate(paths):
            self.update(i, p)

    def conflicting(
        self, agent: int, candidates: Sequence[int] | None = None, deadline: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Robots conflicting with ``agent`` (sorted) and each pair's earliest conflict time.

        Raises:
            PlannerTimeoutError: ``time.perf_counter()`` passed ``deadline`` (s) meanwhile.
        """
        path = self.paths[agent]
        if path is None:
            return np.zeros(0, np.int64), np.zeros(0)
        allowed = None if candidates is None else {int(c) for c in candidates}
        k = self.k
        first: dict[int, float] = {}
        for c, s, e in zip(path.occ_cell.tolist(), path.occ_start.tolist(),
                           path.occ_end.tolist()):  # fmt: skip
            check_deadline(deadline)
            for b, ivs in self._cells.get(c, {}).items():
                if b == agent or (allowed is not None and b not in allowed):
                    continue
                for s2, e2 in ivs:
                    if s2 < e + k and s < e2 + k:
                        t = max(s, s2, 0.0)
                        if t < first.get(b, np.inf):
                            first[b] = t
        robots = sorted(first)
        return np.asarray(robots, np.int64), np.asarray([first[b] for b in robots])
