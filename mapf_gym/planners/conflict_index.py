"""Per-robot conflict queries over every robot's current grid path (PBS, LNS, CBS).

:class:`ConflictIndex` keeps a padded cell matrix of the robots' paths and answers, with one
compiled scan, which robots conflict with robot ``i`` (and when), or every conflict of robot
``i`` as :class:`~mapf_gym.planners.conflicts.Conflict` objects, for planners that change one
path at a time. The conflict rules are those of :mod:`~mapf_gym.planners.conflicts`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np

from mapf_gym.planners.conflicts import OPEN, Conflict
from mapf_gym.planners.stop import check_deadline, deadline_ns, resume_interrupt, stop_requested


class ConflictIndex:
    """Padded cell matrix of every robot's current path, for per-robot conflict queries.

    Args:
        num_agents: number of robots.
        k: robustness (timesteps).
        goals: flat goal cell per robot (rows start as "parked at goal" until set).

    >>> idx = ConflictIndex(2, 0, np.array([2, 0]))
    >>> idx.set(0, np.array([0, 1, 2])); idx.set(1, np.array([2, 1, 0]))
    >>> idx.conflicting(0)
    (array([1]), array([1]))
    """

    def __init__(self, num_agents: int, k: int, goals: np.ndarray):
        self.k = int(k)
        self.num_agents = num_agents
        self.horizon = 16
        self.cells = np.repeat(np.asarray(goals, np.int64)[:, None], self.horizon, axis=1)
        self.objects: list[object | None] = [None] * num_agents
        self.lengths = np.ones(num_agents, np.int64)

    def _grow(self, length: int) -> None:
        need = length + self.k + 2
        if need <= self.horizon:
            return
        new = max(need, self.horizon + self.horizon // 2)
        ext = np.repeat(self.cells[:, -1:], new - self.horizon, axis=1)
        self.cells = np.concatenate([self.cells, ext], axis=1)
        self.horizon = new

    def set(self, agent: int, cells: np.ndarray, obj: object | None = None) -> None:
        """Store robot ``agent``'s cell path (``obj``: the path object, for :meth:`sync`)."""
        n = len(cells)
        self._grow(n)
        self.cells[agent, :n] = cells
        self.cells[agent, n:] = cells[-1]
        self.lengths[agent] = n
        self.objects[agent] = obj

    def update(self, agent: int, path: object) -> None:
        """Store robot ``agent``'s path object (a :class:`GridPath`-like with ``.cells``)."""
        self.set(agent, path.cells, path)  # type: ignore[attr-defined]

    def sync(self, paths: Sequence[object]) -> None:
        """Update the rows whose path object differs from ``paths[i]`` (needs ``.cells``)."""
        for i, p in enumerate(paths):
            if self.objects[i] is not p:
                self.set(i, p.cells, p)  # type: ignore[attr-defined]

    def conflicting(
        self, agent: int, candidates: np.ndarray | None = None, deadline: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Robots whose path conflicts with ``agent``'s, and the earliest conflict time each.

        Args:
            agent: the robot.
            candidates: robots to check (default: all others).
            deadline: ``time.perf_counter()`` time (s) after which the scan gives up.

        Returns:
            ``(robots, times)`` int arrays, robots ascending.

        Raises:
            PlannerTimeoutError: the deadline passed during the scan (at large ``k`` one scan
                takes up to 0.5 s).
        """
        mask = np.ones(self.num_agents, np.bool_)
        if candidates is not None:
            mask[:] = False
            mask[np.asarray(candidates, np.int64)] = True
        mask[agent] = False
        while True:  # a stop for Ctrl-C whose handler did not raise: scan again
            times, done = _row_conflicts(
                self.cells, self.lengths, int(agent), self.k, mask, deadline_ns(deadline)
            )
            resume_interrupt()
            if done:
                break
            check_deadline(deadline)
        robots = np.flatnonzero(times >= 0)
        return robots, times[robots]

    def conflicts_of(self, agent: int) -> list[Conflict]:
        """Every conflict of robot ``agent``'s path with the others' (stored rows).

        The same conflicts as :func:`find_conflicts` on ``agent`` and the robots it conflicts
        with, keeping those that involve ``agent`` (edge conflicts name ``agent`` first).
        """
        others, _ = self.conflicting(agent)
        if len(others) == 0:
            return []
        rows = _pair_rows(self.cells, self.lengths, int(agent), others, self.k)
        kinds = ("vertex", "target", "edge")
        return [Conflict(kinds[r[0]], r[1], r[2], r[3], r[4], r[5], r[6]) for r in rows.tolist()]


@nb.njit(cache=True)
def _path_runs(cells, n):
    """Runs ``(cell, start, end)`` of a path of ``n`` steps; the last run ends at ``OPEN``."""
    m = 1
    for t in range(1, n):
        if cells[t] != cells[t - 1]:
            m += 1
    out = np.empty((m, 3), np.int64)
    j = 0
    out[0, 0] = cells[0]
    out[0, 1] = 0
    for t in range(1, n):
        if cells[t] != cells[t - 1]:
            out[j, 2] = t - 1
            j += 1
            out[j, 0] = cells[t]
            out[j, 1] = t
    out[j, 2] = OPEN
    return out


@nb.njit(cache=True)
def _pair_rows(cells, lengths, a, others, k):
    """Every conflict of robot ``a`` with each robot of ``others``, as :func:`find_conflicts`.

    Rows ``(kind, first, second, cell, cell2, t_first, t_second)``, kind 0 vertex, 1 target,
    2 edge. Vertex rows pair two runs in one cell whose times come within ``k`` (the earlier
    run's robot first, ``a`` first on a tie); edge rows have ``a`` first.
    """
    ra = _path_runs(cells[a], lengths[a])
    out = np.empty((16, 7), np.int64)
    m = 0
    for bi in range(len(others)):
        b = others[bi]
        rb = _path_runs(cells[b], lengths[b])
        for i in range(ra.shape[0]):
            for j in range(rb.shape[0]):
                if ra[i, 0] != rb[j, 0]:
                    continue
                if ra[i, 1] <= rb[j, 1]:
                    x, y, e, late = a, b, ra[i], rb[j]
                else:
                    x, y, e, late = b, a, rb[j], ra[i]
                if late[1] > e[2] + k:
                    continue
                tb = late[1]
                ta = e[1] if e[1] > tb - k else tb - k
                if m == out.shape[0]:
                    bigger = np.empty((2 * m, 7), np.int64)
                    bigger[:m] = out
                    out = bigger
                out[m, 0] = 1 if (e[2] == OPEN and ta > e[1]) else 0
                out[m, 1] = x
                out[m, 2] = y
                out[m, 3] = e[0]
                out[m, 4] = e[0]
                out[m, 5] = ta
                out[m, 6] = tb
                m += 1
        last = min(lengths[a], lengths[b]) - 1
        for t in range(last):
            u = cells[a, t]
            v = cells[a, t + 1]
            if u != v and cells[b, t] == v and cells[b, t + 1] == u:
                if m == out.shape[0]:
                    bigger = np.empty((2 * m, 7), np.int64)
                    bigger[:m] = out
                    out = bigger
                out[m, 0] = 2
                out[m, 1] = a
                out[m, 2] = b
                out[m, 3] = u
                out[m, 4] = v
                out[m, 5] = t
                out[m, 6] = t
                m += 1
    return out[:m]


@nb.njit(cache=True)
def _row_conflicts(cells, lengths, a, k, mask, deadline):
    """Earliest conflict time of robot ``a`` with each robot (-1: none), padded rows.

    Returns ``(times, done)``; ``done`` is False when
    :func:`~mapf_gym.planners.stop.stop_requested` stopped it (polled every ~65k steps).
    """
    n, horizon = cells.shape
    out = np.full(n, -1, np.int64)
    work = 0
    poll_at = 0
    for b in range(n):
        if not mask[b]:
            continue
        last = max(lengths[a], lengths[b]) + k
        if last > horizon - 1:
            last = horizon - 1
        work += (last + 1) * (2 * k + 1)
        if work >= poll_at:
            poll_at = work + 65536
            if stop_requested(deadline):
                return out, False
        best = -1
        for t in range(last + 1):
            if best >= 0 and t - k > best:
                break
            ca = cells[a, t]
            lo = t - k if t - k > 0 else 0
            hi = t + k if t + k < horizon - 1 else horizon - 1
            for tb in range(lo, hi + 1):
                if cells[b, tb] == ca:
                    tt = tb if tb < t else t
                    if best < 0 or tt < best:
                        best = tt
                    break
            if t + 1 < horizon and cells[a, t + 1] != ca:
                if cells[b, t] == cells[a, t + 1] and cells[b, t + 1] == ca:
                    if best < 0 or t < best:
                        best = t
        out[b] = best
    return out, True
