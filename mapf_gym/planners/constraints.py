"""The constraint table of the grid low level, and the grid single-agent path type.

One :class:`ConstraintTable` answers every question the grid low level (``search.py``) asks:

* **hard reservations** from other robots' paths (PP, PBS, LNS): :meth:`reserve` /
  :meth:`release` a :class:`GridPath`. A reserved path blocks each of its cells ``c`` at time
  ``t`` for the window ``[t - k, t + k]`` (k-robust inflation, ``k = 0`` plain vertex
  conflicts), blocks the reverse of each of its moves (no swaps), and, with ``park=True``
  (the default), blocks its final cell forever from ``arrival - k`` on (robots stay at goal).
* **negative constraints** (CBS): :meth:`add_vertex` forbids a cell at a time (or a time
  range), :meth:`add_edge` forbids one move ``u -> v`` leaving ``u`` at time ``t``,
  :meth:`add_vertex_from` forbids a cell at every time from ``t`` on (target reasoning), and
  :meth:`add_finish_after` forbids the searched robot to finish (stay at its goal for good)
  at or before a time, while it may still pass its goal earlier (a length constraint). These
  are not inflated (they say exactly what is forbidden). ``remove_*`` undo them.
* **the goal rule**: a robot may only finish at time ``t`` if its goal is free at every time
  ``>= t`` (see :meth:`goal_last`); the low level enforces it.
* **a soft table** (conflict-avoidance, for CBS/LNS tie-breaking): :meth:`soft_reserve` /
  :meth:`soft_release` count other robots' occupancy (same inflation, parks and swaps); the
  low level prefers, among equal-cost paths, the one with the fewest soft conflicts.

Everything is a reference count, so any mix of add/remove in any order is exact. Cells are flat
indices ``y * width + x``; times are integer timesteps; the table grows its horizon on demand.
All arrays are numpy so that the numba low level reads them directly. Memory is about
``10 * cells * horizon`` bytes per layer, so reuse one table per search and add/remove
entries rather than building a table per low-level call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numba as nb
import numpy as np

from mapf_gym.maps.grid import GridMap

#: "Never" for park times.
NEVER = np.int64(2**40)
_NONE = np.zeros(0, np.int64)


@dataclass(frozen=True, eq=False)
class GridPath:
    """A single-agent grid path, one state per timestep from time 0 to arrival.

    Attributes:
        states: int64 ``[T + 1]``: flat cell (standard model) or ``cell * 4 + heading``
            (rotation model) at times ``0..T``.
        cells: int64 ``[T + 1]``: flat cell index ``y * width + x`` at times ``0..T``.

    The robot stays at ``cells[-1]`` (its goal) after time ``T`` (the goal rule), so
    ``cost == T`` (the arrival time, in timesteps).
    """

    states: np.ndarray
    cells: np.ndarray

    @property
    def cost(self) -> float:
        """Arrival time (timesteps)."""
        return float(len(self.cells) - 1)

    @property
    def arrival(self) -> int:
        """Arrival time as an int."""
        return len(self.cells) - 1

    @property
    def goal(self) -> int:
        """Final cell."""
        return int(self.cells[-1])

    def __len__(self) -> int:
        return len(self.cells)


@nb.njit(cache=True)
def _apply_path(occ, edge, cells, width, k, sign, with_last, first_t, last_t):
    """Add ``sign`` to the inflated cell windows and reverse-move entries of one path.

    ``first_t`` / ``last_t`` (per cell) widen to cover every window added.
    """
    n = cells.shape[0]
    horizon = occ.shape[0]
    last = n if with_last else n - 1
    for t in range(last):
        c = cells[t]
        lo = t - k if t - k > 0 else 0
        hi = t + k + 1 if t + k + 1 < horizon else horizon
        for tt in range(lo, hi):
            occ[tt, c] += sign
        if sign > 0:
            first_t[c] = min(first_t[c], lo)
            last_t[c] = max(last_t[c], hi - 1)
    for t in range(n - 1):
        a = cells[t]
        b = cells[t + 1]
        if a != b:
            diff = a - b  # direction from b back to a
            if diff == -width:
                d = 0
            elif diff == 1:
                d = 1
            elif diff == width:
                d = 2
            else:
                d = 3
            edge[t, b, d] += sign


def move_direction(u: int, v: int, width: int) -> int:
    """Heading (0 N, 1 E, 2 S, 3 W) of the move between 4-neighbour flat cells ``u -> v``.

    >>> move_direction(5, 1, 4), move_direction(5, 6, 4), move_direction(5, 9, 4)
    (0, 1, 2)
    """
    diff = v - u
    if diff == -width:
        return 0
    if diff == 1:
        return 1
    if diff == width:
        return 2
    if diff == -1:
        return 3
    raise ValueError(f"cells {u} and {v} are not 4-neighbours on a map of width {width}")


class _Layer:
    """Reference-counted vertex, edge and park tables (one for hard, one for soft)."""

    def __init__(self, num_cells: int, horizon: int):
        self.occ = np.zeros((horizon, num_cells), dtype=np.int16)
        self.edge = np.zeros((horizon, num_cells, 4), dtype=np.int16)
        self.park_from = np.full(num_cells, NEVER, dtype=np.int64)
        self.parks: dict[int, dict[int, int]] = {}  # cell -> park time -> count
        self.used = 0  # one past the latest time with a nonzero occ/edge entry ever
        # per cell, bounds on the times its occ entries were ever nonzero (only widen; the
        # searches scan a cell's column between them instead of over the whole horizon)
        self.first_t = np.full(num_cells, NEVER, dtype=np.int64)
        self.last_t = np.full(num_cells, -1, dtype=np.int64)

    def grow(self, horizon: int) -> None:
        old = self.occ.shape[0]
        if horizon <= old:
            return
        new = max(horizon, old + old // 4 + 8)
        occ = np.zeros((new, self.occ.shape[1]), dtype=np.int16)
        occ[:old] = self.occ
        edge = np.zeros((new, self.edge.shape[1], 4), dtype=np.int16)
        edge[:old] = self.edge
        self.occ, self.edge = occ, edge

    def park(self, cell: int, t: int, sign: int) -> None:
        times = self.parks.get(cell)
        if times is None:
            times = self.parks[cell] = {}
        count = times.get(t, 0) + sign
        if count < 0:
            raise ValueError(f"released a park at cell {cell} time {t} that was never added")
        if count:
            times[t] = count
        else:
            del times[t]
        if times:
            self.park_from[cell] = min(times)
        else:
            del self.parks[cell]
            self.park_from[cell] = NEVER

    def static_time(self) -> int:
        # every park starts before ``used`` (parks are at a path's end, occ entries extend
        # k + 1 steps beyond), so nothing changes from ``used`` on
        return self.used


class ConstraintTable:
    """Hard and soft space-time constraints for one grid low-level search.

    Args:
        grid: the map (its width fixes flat indices).
        k: k-robustness of reserved paths (timesteps, ``>= 0``).
        horizon: initial number of timesteps stored; grows on demand.

    >>> g = GridMap.from_ascii('....')
    >>> table = ConstraintTable(g, k=1)
    >>> p = GridPath(np.array([0, 1]), np.array([0, 1]))
    >>> table.reserve(p)
    >>> table.blocked(0, 0), table.blocked(0, 1), table.blocked(0, 2), table.blocked(1, 5)
    (True, True, False, True)
    >>> table.release(p)
    >>> table.blocked(1, 5)
    False
    """

    def __init__(self, grid: GridMap, k: int = 0, horizon: int = 64):
        if k < 0 or int(k) != k:
            raise ValueError(f"k must be a non-negative integer for grid models, got {k}")
        self.grid = grid
        self.width = grid.width
        self.num_cells = grid.width * grid.height
        self.k = int(k)
        self.hard = _Layer(self.num_cells, max(horizon, 4))
        self.soft = _Layer(self.num_cells, 4)
        self.num_soft = 0
        self.num_reserved = 0  # paths held by reserve() (PP, PBS, LNS); CBS adds constraints
        self._finish_after: dict[int, int] = {}  # time -> count of length constraints
        self.finish_after = -1  # the searched robot may only finish after this time

    # ----------------------------------------------------------------- paths
    def _path(self, layer: _Layer, path: GridPath, sign: int, park: bool) -> None:
        cells = path.cells
        need = len(cells) + self.k + 1
        if need > layer.occ.shape[0]:
            layer.grow(need)
        _apply_path(layer.occ, layer.edge, cells, self.width, self.k, sign, not park,
                    layer.first_t, layer.last_t)  # fmt: skip
        if need > layer.used:
            layer.used = need
        if park:
            t = len(cells) - 1 - self.k
            layer.park(int(cells[-1]), t if t > 0 else 0, sign)

    def reserve(self, path: GridPath, park: bool = True) -> None:
        """Block a robot's path for the searched robot (k-inflated; parked at its end)."""
        self._path(self.hard, path, 1, park)
        self.num_reserved += 1

    def release(self, path: GridPath, park: bool = True) -> None:
        """Undo :meth:`reserve` of the same path (same ``park``)."""
        self._path(self.hard, path, -1, park)
        self.num_reserved -= 1

    def soft_reserve(self, path: GridPath, park: bool = True) -> None:
        """Count a path in the soft conflict-avoidance table (tie-breaking only)."""
        self._path(self.soft, path, 1, park)
        self.num_soft += 1

    def soft_release(self, path: GridPath, park: bool = True) -> None:
        """Undo :meth:`soft_reserve`."""
        self._path(self.soft, path, -1, park)
        self.num_soft -= 1

    # ------------------------------------------------------------ constraints
    def add_vertex(self, cell: int, t: int, t_end: int | None = None, sign: int = 1) -> None:
        """Forbid ``cell`` at every time in ``[t, t_end]`` (``t_end`` defaults to ``t``)."""
        t_end = t if t_end is None else t_end
        if t < 0 or t_end < t:
            raise ValueError(f"bad vertex constraint time range [{t}, {t_end}]")
        self.hard.grow(t_end + 2)
        self.hard.occ[t : t_end + 1, cell] += sign
        if sign > 0:
            self.hard.first_t[cell] = min(self.hard.first_t[cell], t)
            self.hard.last_t[cell] = max(self.hard.last_t[cell], t_end)
        self.hard.used = max(self.hard.used, t_end + 2)

    def remove_vertex(self, cell: int, t: int, t_end: int | None = None) -> None:
        """Undo :meth:`add_vertex`."""
        self.add_vertex(cell, t, t_end, sign=-1)

    def add_edge(self, u: int, v: int, t: int, sign: int = 1) -> None:
        """Forbid the move ``u -> v`` leaving ``u`` at time ``t`` (arriving at ``t + 1``)."""
        d = move_direction(u, v, self.width)
        self.hard.grow(t + 2)
        self.hard.edge[t, u, d] += sign
        self.hard.used = max(self.hard.used, t + 2)

    def remove_edge(self, u: int, v: int, t: int) -> None:
        """Undo :meth:`add_edge`."""
        self.add_edge(u, v, t, sign=-1)

    def add_vertex_from(self, cell: int, t: int, sign: int = 1) -> None:
        """Forbid ``cell`` at every time ``>= t`` (``sign=-1`` undoes it)."""
        if t < 0:
            raise ValueError(f"bad vertex-from constraint time {t}")
        self.hard.park(int(cell), int(t), sign)
        self.hard.used = max(self.hard.used, int(t) + 1)

    def add_finish_after(self, t: int, sign: int = 1) -> None:
        """Forbid the searched robot to arrive for good at any time ``<= t`` (``sign=-1``: undo).

        The robot may visit its goal earlier; it just may not stop there by ``t``. Applies to
        whichever robot :meth:`GridSolver.plan` searches next, so add it per call.
        """
        count = self._finish_after.get(int(t), 0) + sign
        if count < 0:
            raise ValueError(f"removed a finish-after constraint at time {t} that was never added")
        if count:
            self._finish_after[int(t)] = count
        else:
            self._finish_after.pop(int(t), None)
        self.finish_after = max(self._finish_after, default=-1)

    # ---------------------------------------------------------------- queries
    def blocked(self, cell: int, t: int) -> bool:
        """Whether the searched robot may not be at ``cell`` at time ``t`` (hard)."""
        layer = self.hard
        if t >= layer.park_from[cell]:
            return True
        return bool(t < layer.occ.shape[0] and layer.occ[t, cell] > 0)

    def edge_blocked(self, u: int, v: int, t: int) -> bool:
        """Whether the move ``u -> v`` leaving at time ``t`` is forbidden (hard)."""
        d = move_direction(u, v, self.width)
        return bool(t < self.hard.edge.shape[0] and self.hard.edge[t, u, d] > 0)

    def goal_last(self, cell: int) -> int:
        """Latest time ``cell`` is hard-blocked by a reservation or constraint (-1 if never).

        A robot with goal ``cell`` may only finish (stay there forever) at a time after this.
        Returns :data:`NEVER` when the cell is parked on by another robot. Includes the
        finish-after constraint (:meth:`add_finish_after`).
        """
        if self.hard.park_from[cell] < NEVER:
            return int(NEVER)
        lo, hi = int(self.hard.first_t[cell]), int(self.hard.last_t[cell])
        col = np.flatnonzero(self.hard.occ[lo : hi + 1, cell]) if hi >= lo else _NONE
        return max(lo + int(col[-1]) if len(col) else -1, self.finish_after)

    def static_time(self) -> int:
        """A time after which no hard (or soft) entry changes: the search collapses time there."""
        t = max(self.hard.static_time(), self.finish_after + 1)
        if self.num_soft:
            t = max(t, self.soft.static_time())
        return t


class ReservationSet:
    """Keeps a table's reserved paths equal to a target set with as few changes as possible.

    Works with any table offering ``reserve(path)`` / ``release(path)`` (grid or
    continuous; with ``soft=True``: ``soft_reserve`` / ``soft_release``), so high levels that
    plan each robot against a changing set of others (PBS, LNS) pay only for the difference
    between consecutive sets. Use either :meth:`sync` or :meth:`sync_masked` on one object.

    >>> g = GridMap.from_ascii('...')
    >>> rs = ReservationSet(ConstraintTable(g))
    >>> p = GridPath(np.array([0]), np.array([0]))
    >>> rs.sync({3: p}); rs.table.blocked(0, 7)
    True
    >>> rs.sync({}); rs.table.blocked(0, 7)
    False
    """

    def __init__(self, table: Any, soft: bool = False):
        self.table = table
        self.soft = soft
        self._reserve = table.soft_reserve if soft else table.reserve
        self._release = table.soft_release if soft else table.release
        self.reserved: dict[int, object] = {}
        self._have = np.zeros(0, np.bool_)
        self._ids = np.zeros(0, np.int64)

    def sync(self, target: dict[int, object]) -> None:
        """Make the reserved paths exactly ``target`` (robot -> path object)."""
        reserved = self.reserved
        for agent in [a for a, p in reserved.items() if target.get(a) is not p]:
            self._release(reserved.pop(agent))
        for agent, path in target.items():
            if agent not in reserved:
                self._reserve(path)
                reserved[agent] = path
        self._have = np.zeros(0, np.bool_)  # sync_masked rebuilds its arrays from reserved

    def sync_masked(self, paths: list, want: np.ndarray, ids: np.ndarray | None = None) -> None:
        """Vectorised :meth:`sync`: reserve ``paths[i]`` exactly for the ``i`` with ``want[i]``.

        Args:
            paths: every robot's current path object.
            want: bool ``[robots]``.
            ids: ``id()`` of each path (pass it when syncing several sets on one list).
        """
        n = len(paths)
        if ids is None:
            ids = np.fromiter(map(id, paths), np.int64, n)
        if len(self._have) != n:
            self._have = np.zeros(n, np.bool_)
            self._ids = np.zeros(n, np.int64)
            for a in self.reserved:
                self._have[a] = True
                self._ids[a] = id(self.reserved[a])
        changed = ids != self._ids
        have = self._have
        for a in np.flatnonzero(have & (~want | changed)).tolist():
            self._release(self.reserved.pop(a))
        for a in np.flatnonzero(want & (~have | changed)).tolist():
            self._reserve(paths[a])
            self.reserved[a] = paths[a]
        self._have = want.copy()
        self._ids = np.where(want, ids, 0)
