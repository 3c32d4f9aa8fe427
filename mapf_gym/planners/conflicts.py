"""Conflict detection between grid paths (standard and rotation models).

Paths here are int arrays of flat cells ``y * width + x``, one per timestep from time 0 to
arrival; after arrival a robot stays at its last cell forever (the goal rule). Two robots
conflict when:

* **vertex** (``k = 0``) / **k-robust**: robot ``a`` is at cell ``c`` at time ``t_a`` and robot
  ``b`` at ``c`` at time ``t_b`` with ``|t_a - t_b| <= k``;
* **target**: the same, where ``a`` is already parked at its goal (``t_a`` after its arrival;
  CBS resolves it by making ``a`` arrive after ``t_a`` or keeping ``b`` off ``c`` at ``t_b``);
* **edge** (swap): ``a`` moves ``c -> c2`` while ``b`` moves ``c2 -> c``, both leaving at ``t``.

:func:`find_conflicts` scans a whole set of paths (all or only the earliest conflict) and
:func:`first_conflict` checks one pair; :class:`~mapf_gym.planners.conflict_index.ConflictIndex`
answers "which robots does robot ``i`` conflict with" fast for planners that change one path
at a time (PBS, LNS, CBS).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import numba as nb
import numpy as np

#: End time of a robot's final (parked) run.
OPEN = np.int64(2**40)


class Conflict(NamedTuple):
    """One conflict between robots ``a`` and ``b``.

    Attributes:
        kind: ``"vertex"`` (includes k-robust), ``"target"`` or ``"edge"``.
        a: first robot (for ``"target"``: the robot parked at its goal).
        b: second robot.
        cell: the shared cell (vertex/target), or the cell ``a`` leaves (edge).
        cell2: equal to ``cell`` (vertex/target), or the cell ``a`` enters (edge).
        t_a: time ``a`` is at ``cell`` (vertex/target) or leaves it (edge).
        t_b: time ``b`` is at ``cell`` (vertex/target) or leaves ``cell2`` (edge; = ``t_a``).
    """

    kind: str
    a: int
    b: int
    cell: int
    cell2: int
    t_a: int
    t_b: int

    @property
    def time(self) -> int:
        """Earliest time involved (conflicts are ordered by it)."""
        return min(self.t_a, self.t_b)


def _runs(paths: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
    agents, cells, starts, ends = [], [], [], []
    for i, p in enumerate(paths):
        p = np.asarray(p, dtype=np.int64)
        change = np.flatnonzero(p[1:] != p[:-1]) + 1
        first = np.concatenate(([0], change))
        end = np.concatenate((change - 1, [OPEN]))
        agents.append(np.full(len(first), i, np.int64))
        cells.append(p[first])
        starts.append(first.astype(np.int64))
        ends.append(end.astype(np.int64))
    return tuple(np.concatenate(x) for x in (agents, cells, starts, ends))


@nb.njit(cache=True)
def _vertex_scan(agent, cell, start, end, k, limit):
    order = np.argsort(cell * (1 << 22) + start, kind="mergesort")
    n = len(order)
    out = np.empty((min(limit, 1 << 16), 6), np.int64)
    m = 0
    for ii in range(n):
        i = order[ii]
        for jj in range(ii + 1, n):
            j = order[jj]
            if cell[j] != cell[i] or start[j] > end[i] + k:
                break
            if agent[j] == agent[i]:
                continue
            tb = start[j]
            ta = start[i] if start[i] > tb - k else tb - k
            target = 1 if (end[i] == OPEN and ta > start[i]) else 0
            if m == out.shape[0]:
                if m >= limit:
                    return out[:m]
                bigger = np.empty((2 * m, 6), np.int64)
                bigger[:m] = out
                out = bigger
            out[m, 0] = agent[i]
            out[m, 1] = agent[j]
            out[m, 2] = cell[i]
            out[m, 3] = ta
            out[m, 4] = tb
            out[m, 5] = target
            m += 1
    return out[:m]


def _edge_rows(paths: Sequence[np.ndarray]) -> np.ndarray:
    """Swap conflicts as int rows ``(a, b, u, v, t)``: ``a`` moves ``u -> v`` leaving at ``t``."""
    keys, agents, frm = [], [], []
    for i, p in enumerate(paths):
        p = np.asarray(p, dtype=np.int64)
        j = np.flatnonzero(p[1:] != p[:-1])
        a, b = p[j], p[j + 1]
        keys.append(np.stack([j, np.minimum(a, b), np.maximum(a, b)], axis=1))
        agents.append(np.full(len(j), i, np.int64))
        frm.append(a)
    empty = np.zeros((0, 5), np.int64)
    if not keys:
        return empty
    key, agent, src = np.concatenate(keys), np.concatenate(agents), np.concatenate(frm)
    if len(key) < 2:
        return empty
    order = np.lexsort((agent, key[:, 2], key[:, 1], key[:, 0]))
    key, agent, src = key[order], agent[order], src[order]
    equal = np.all(key[1:] == key[:-1], axis=1)
    first = np.flatnonzero(equal & ~np.concatenate(([False], equal[:-1])))
    ends = np.flatnonzero(equal & ~np.concatenate((equal[1:], [False]))) + 1
    pairs_x, pairs_y = [], []
    two = ends - first == 1
    pairs_x.append(first[two])
    pairs_y.append(ends[two])
    for j, e in zip(first[~two].tolist(), ends[~two].tolist()):  # 3+ robots on one edge
        for x in range(j, e + 1):
            for y in range(x + 1, e + 1):
                pairs_x.append(np.array([x]))
                pairs_y.append(np.array([y]))
    x, y = np.concatenate(pairs_x), np.concatenate(pairs_y)
    x, y = x[src[x] != src[y]], y[src[x] != src[y]]
    t, u = key[x, 0], src[x]
    v = key[x, 1] + key[x, 2] - u
    return np.stack([agent[x], agent[y], u, v, t], axis=1)


def _edge_conflict(row: list[int]) -> Conflict:
    a, b, u, v, t = row
    if a > b:  # the lower index first: it moves v -> u
        a, b, u, v = b, a, v, u
    return Conflict("edge", a, b, u, v, t, t)


def conflict_pairs(
    paths: Sequence[np.ndarray], k: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every conflicting pair of robots and its earliest conflict time, without objects.

    Returns:
        ``(a, b, time)`` int arrays with ``a < b``, one entry per pair, sorted by pair.

    >>> conflict_pairs([np.array([0, 1]), np.array([1, 0]), np.array([5, 1])])
    (array([0, 0]), array([1, 2]), array([0, 1]))
    """
    if len(paths) < 2:
        z = np.zeros(0, np.int64)
        return z, z.copy(), z.copy()
    agent, cell, start, end = _runs(paths)
    rows = _vertex_scan(agent, cell, start, end, int(k), 10**9)
    edges = _edge_rows(paths)
    a = np.concatenate([rows[:, 0], edges[:, 0]])
    b = np.concatenate([rows[:, 1], edges[:, 1]])
    t = np.concatenate([np.minimum(rows[:, 3], rows[:, 4]), edges[:, 4]])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    order = np.lexsort((t, hi, lo))
    lo, hi, t = lo[order], hi[order], t[order]
    keep = np.ones(len(lo), np.bool_)
    keep[1:] = (lo[1:] != lo[:-1]) | (hi[1:] != hi[:-1])
    return lo[keep], hi[keep], t[keep]


def find_conflicts(
    paths: Sequence[np.ndarray], k: int = 0, first_only: bool = False, limit: int = 10**6
) -> list[Conflict]:
    """Every conflict between the given cell paths, earliest first.

    Args:
        paths: per robot, int flat cells at times ``0..arrival`` (e.g. ``GridPath.cells``).
        k: robustness (timesteps).
        first_only: return at most the earliest conflict.
        limit: stop collecting vertex conflicts after this many.

    Returns:
        Conflicts sorted by (time, a, b); each pair of runs in one cell is reported once.

    >>> find_conflicts([np.array([0, 1, 2]), np.array([2, 1, 0])])[0]
    Conflict(kind='vertex', a=0, b=1, cell=1, cell2=1, t_a=1, t_b=1)
    >>> [c.kind for c in find_conflicts([np.array([0, 1]), np.array([1, 0])])]
    ['edge']
    >>> find_conflicts([np.array([0, 1]), np.array([2, 1])], k=1)[0].kind
    'vertex'
    """
    if len(paths) < 2:
        return []
    agent, cell, start, end = _runs(paths)
    rows = _vertex_scan(agent, cell, start, end, int(k), int(limit))
    out = [
        Conflict("target" if r[5] else "vertex", int(r[0]), int(r[1]), int(r[2]), int(r[2]),
                 int(r[3]), int(r[4]))
        for r in rows.tolist()
    ]  # fmt: skip
    out.extend(_edge_conflict(r) for r in _edge_rows(paths).tolist())
    out.sort(key=lambda c: (c.time, c.a, c.b, c.kind))
    return out[:1] if first_only else out


def first_conflict(path_a: np.ndarray, path_b: np.ndarray, k: int = 0) -> Conflict | None:
    """The earliest conflict between two cell paths (robots 0 and 1), or ``None``."""
    found = find_conflicts([path_a, path_b], k, first_only=True)
    return found[0] if found else None
