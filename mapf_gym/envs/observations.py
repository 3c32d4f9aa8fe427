"""Per-robot observations, computed for all robots at once in one compiled pass.

Each robot sees a flat float32 vector (the README lists the fields; ``FIELDS`` and
:meth:`ObservationLayout.describe` say which slice is which, with units and bounds).
Relative quantities are in the robot's own frame (x ahead, y to its right, as the world's
y grows downwards), distances in cells, speeds relative to the robot's limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from mapf_gym.execution.protocol import Executor
from mapf_gym.maps.grid import GridMap
from mapf_gym.robot import RobotModel

#: Per-robot fields before the neighbours and the patch: (name, size, meaning).
FIELDS = (
    ("position", 2, "x / map width, y / map height, in [0, 1]"),
    ("heading", 2, "cos, sin of the heading"),
    ("speed", 2, "forward speed / max_speed, turn rate / max_angular_speed"),
    ("waypoint", 2, "current drive target relative, robot frame, cells"),
    ("goal", 2, "goal cell centre relative, robot frame, cells"),
    ("progress", 1, "fraction of its ADG actions completed"),
    ("released", 1, "1 if its next action is released (may start now), else 0"),
    ("pending", 1, "unmet ADG dependencies of its next action"),
    ("waiting", 1, "seconds its next action has waited for a release"),
    ("finished", 1, "1 once done and at rest on its goal"),
)


@dataclass(frozen=True)
class ObservationLayout:
    """Sizes, slices and bounds of the observation vector.

    Args:
        neighbours: K, the nearest robots seen (within ``neighbour_radius`` cells).
        neighbour_radius: sensing radius, cells.
        patch_radius: P, the occupancy patch is ``(2P+1) x (2P+1)`` cells around the robot.
        extent: the map's larger side, cells (bounds of relative positions).
        max_pending: upper bound of ``pending``.
        max_time: upper bound of ``waiting``, seconds.
    """

    neighbours: int
    neighbour_radius: float
    patch_radius: int
    extent: float
    max_pending: float
    max_time: float

    @property
    def base_size(self) -> int:
        """Size of the per-robot fields."""
        return sum(size for _, size, _ in FIELDS)

    @property
    def size(self) -> int:
        """Length of the whole vector."""
        side = 2 * self.patch_radius + 1
        return self.base_size + 5 * self.neighbours + side * side

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` float32 arrays of the vector's length."""
        e, r = self.extent, self.neighbour_radius
        per = {
            "position": (0.0, 1.0), "heading": (-1.0, 1.0), "speed": (-1.0, 1.0),
            "waypoint": (-e, e), "goal": (-e, e), "progress": (0.0, 1.0),
            "released": (0.0, 1.0), "pending": (0.0, self.max_pending),
            "waiting": (0.0, self.max_time), "finished": (0.0, 1.0),
        }  # fmt: skip
        low, high = [], []
        for name, size, _ in FIELDS:
            low += [per[name][0]] * size
            high += [per[name][1]] * size
        neighbour_low, neighbour_high = [0.0, -r, -r, -2.0, -2.0], [1.0, r, r, 2.0, 2.0]
        low += neighbour_low * self.neighbours
        high += neighbour_high * self.neighbours
        side = 2 * self.patch_radius + 1
        low += [0.0] * side * side
        high += [1.0] * side * side
        return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)

    def describe(self) -> list[tuple[str, int, int, str]]:
        """``(name, start, stop, meaning)`` of every field, in order."""
        out, at = [], 0
        for name, size, meaning in FIELDS:
            out.append((name, at, at + size, meaning))
            at += size
        k = self.neighbours
        out.append(
            (
                "neighbours", at, at + 5 * k,
                f"{k} nearest robots within {self.neighbour_radius:g} cells, nearest first, "
                "each (present, dx, dy cells, dvx, dvy / max_speed) in the robot frame",
            )
        )  # fmt: skip
        at += 5 * k
        side = 2 * self.patch_radius + 1
        out.append(("patch", at, at + side * side, f"{side}x{side} cells, 1 = blocked, rows y"))
        return out


@njit(cache=True)
def _buckets(pos, width, height):  # pragma: no cover - compiled
    """Robots sorted by cell: ``(cell [N, 2], start [W H + 1], order [N], sorted pos [N, 2])``.

    Cells in row-major order, the robots of a cell by descending index (the order the
    nearest-robot search breaks distance ties by).
    """
    n = pos.shape[0]
    cell = np.empty((n, 2), dtype=np.int64)
    start = np.zeros(width * height + 1, dtype=np.int64)
    for i in range(n):
        cell[i, 0] = min(max(int(np.floor(pos[i, 0])), 0), width - 1)
        cell[i, 1] = min(max(int(np.floor(pos[i, 1])), 0), height - 1)
        start[cell[i, 1] * width + cell[i, 0] + 1] += 1
    for c in range(width * height):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    spos = np.empty((n, 2))
    for i in range(n - 1, -1, -1):
        c = cell[i, 1] * width + cell[i, 0]
        order[fill[c]] = i
        spos[fill[c], 0], spos[fill[c], 1] = pos[i, 0], pos[i, 1]
        fill[c] += 1
    return cell, start, order, spos


@njit(cache=True)
def _nearest(  # pragma: no cover - compiled
    i, pos, cell, start, order, spos, reach, r2, width, height, best_d, best_j
):
    """Fill ``best_d``/``best_j`` with the nearest robots to ``i`` within ``sqrt(r2)``; count.

    Visits the cells within ``reach`` row by row (each row one run of ``order``); among
    equal distances the first visited comes first.
    """
    k = len(best_d)
    found = 0
    x0, x1 = max(cell[i, 0] - reach, 0), min(cell[i, 0] + reach, width - 1)
    px, py = pos[i, 0], pos[i, 1]
    for y in range(max(cell[i, 1] - reach, 0), min(cell[i, 1] + reach + 1, height)):
        for q in range(start[y * width + x0], start[y * width + x1 + 1]):
            j = order[q]
            if j == i:
                continue
            dx, dy = spos[q, 0] - px, spos[q, 1] - py
            d = dx * dx + dy * dy
            if d <= r2 and (found < k or d < best_d[k - 1]):
                m = found if found < k else k - 1
                while m > 0 and best_d[m - 1] > d:
                    best_d[m] = best_d[m - 1]
                    best_j[m] = best_j[m - 1]
                    m -= 1
                best_d[m] = d
                best_j[m] = j
                if found < k:
                    found += 1
    return found


@njit(inline="always")
def _put(out, i, q, v, low, high):  # pragma: no cover - compiled
    """``out[i, q] = v`` as float32, clipped to ``[low[q], high[q]]``."""
    x = np.float32(v)
    out[i, q] = min(max(x, low[q]), high[q])


@njit(cache=True)
def _own_fields(  # pragma: no cover - compiled
    out, pos, ang, spd, wspd, tgt, goal, status, width, height, scale, low, high, cos, sin
):
    """Write every robot's fields before the neighbours, and its heading's ``cos``, ``sin``.

    ``pos``: [N, 2] cells; ``scale``: (cell size m, max speed m/s, max turn rate rad/s);
    ``status``: tuple of [N] arrays (number of actions, current, released, pending,
    waiting s, finished). The 0/1 flags are written unclipped (always within bounds).
    """
    num, cur, rel, pending, waiting, finished = status
    cs = scale[0]
    for i in range(len(ang)):
        c, s = np.cos(ang[i]), np.sin(ang[i])
        cos[i], sin[i] = c, s
        px, py = pos[i, 0], pos[i, 1]
        _put(out, i, 0, px / width, low, high)
        _put(out, i, 1, py / height, low, high)
        _put(out, i, 2, c, low, high)
        _put(out, i, 3, s, low, high)
        _put(out, i, 4, spd[i] / scale[1], low, high)
        _put(out, i, 5, wspd[i] / scale[2], low, high)
        dx, dy = tgt[i, 0] / cs - px, tgt[i, 1] / cs - py
        _put(out, i, 6, c * dx + s * dy, low, high)
        _put(out, i, 7, -s * dx + c * dy, low, high)
        dx, dy = goal[i, 0] - px, goal[i, 1] - py
        _put(out, i, 8, c * dx + s * dy, low, high)
        _put(out, i, 9, -s * dx + c * dy, low, high)
        _put(out, i, 10, cur[i] / max(num[i], 1) if num[i] > 0 else 1.0, low, high)
        out[i, 11] = 1.0 if cur[i] < rel[i] else 0.0
        _put(out, i, 12, pending[i], low, high)
        _put(out, i, 13, waiting[i], low, high)
        out[i, 14] = 1.0 if finished[i] else 0.0


@njit(cache=True)
def _neighbour_fields(  # pragma: no cover - compiled
    out, pos, vel, cos, sin, radius, k, width, height, low, high
):
    """Write every robot's K neighbour slots (present, dx, dy, dvx, dvy; zeros when empty).

    ``pos``: [N, 2] cells; ``vel``: [N, 2] velocities / max speed; ``radius``: cells.
    Returns the robots' cells ``[N, 2]``. Zeros and the present flag are within every
    slot's bounds, so only the relative values are clipped.
    """
    cell, start, order, spos = _buckets(pos, width, height)
    reach, r2 = int(np.ceil(radius)), radius * radius
    best_d, best_j = np.empty(k), np.empty(k, dtype=np.int64)
    for i in range(len(pos)):
        found = _nearest(i, pos, cell, start, order, spos, reach, r2, width, height, best_d,
                         best_j)  # fmt: skip
        c, s, at = cos[i], sin[i], 15
        for m in range(k):
            if m < found:
                j = best_j[m]
                dx, dy = pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1]
                vx, vy = vel[j, 0] - vel[i, 0], vel[j, 1] - vel[i, 1]
                out[i, at] = 1.0
                _put(out, i, at + 1, c * dx + s * dy, low, high)
                _put(out, i, at + 2, -s * dx + c * dy, low, high)
                _put(out, i, at + 3, c * vx + s * vy, low, high)
                _put(out, i, at + 4, -s * vx + c * vy, low, high)
            else:
                for q in range(5):
                    out[i, at + q] = 0.0
            at += 5
    return cell


@njit(cache=True)
def _patches(out, cell, blocked, at, side):  # pragma: no cover - compiled
    """Copy each robot's ``side`` x ``side`` patch of ``blocked`` into ``out[:, at:]``."""
    for i in range(len(cell)):
        q = at
        for yy in range(side):
            for xx in range(side):
                out[i, q] = blocked[cell[i, 1] + yy, cell[i, 0] + xx]
                q += 1


@njit(cache=True)
def _observe_kernel(  # pragma: no cover - compiled
    pos_m, ang, spd, wspd, vel, tgt, goal, status, blocked, prm, k, p, low, high, out
):
    """Write every robot's observation row into ``out`` ``[N, size]`` (float32).

    pos_m, tgt: [N, 2] metres; ang: [N] rad; spd, wspd: [N] m/s, rad/s; vel: [N, 2] m/s;
    goal: [N, 2] cells; status: see :func:`_own_fields`; blocked: padded occupancy
    [H + 2p, W + 2p] (0/1, within the patch bounds: copied unclipped); prm: (width,
    height cells, radius cells, cell size m, max speed m/s, max turn rate rad/s). Every
    value is clipped to ``[low, high]`` as it is written (three passes over the robots).
    """
    n = pos_m.shape[0]
    width, height, cs, vmax = int(prm[0]), int(prm[1]), prm[3], prm[4]
    pos, vn = np.empty((n, 2)), np.empty((n, 2))
    for i in range(n):
        pos[i, 0], pos[i, 1] = pos_m[i, 0] / cs, pos_m[i, 1] / cs
        vn[i, 0], vn[i, 1] = vel[i, 0] / vmax, vel[i, 1] / vmax
    cos, sin = np.empty(n), np.empty(n)
    _own_fields(out, pos, ang, spd, wspd, tgt, goal, status, width, height, prm[3:], low, high,
                cos, sin)  # fmt: skip
    cell = _neighbour_fields(out, pos, vn, cos, sin, prm[2], k, width, height, low, high)
    _patches(out, cell, blocked, 15 + 5 * k, 2 * p + 1)


class Observer:
    """Computes the ``[N, size]`` float32 observations of every robot of an execution.

    Args:
        layout: the vector's layout.
        grid: the map.
        robot: the robot model (limits, cell size).
    """

    def __init__(self, layout: ObservationLayout, grid: GridMap, robot: RobotModel):
        self.layout, self.grid, self.robot = layout, grid, robot
        p = layout.patch_radius
        blocked = np.ones((grid.height + 2 * p, grid.width + 2 * p), dtype=np.float32)
        blocked[p : p + grid.height, p : p + grid.width] = ~grid.free
        self._blocked = blocked  # padded: outside the map counts as blocked
        self._low, self._high = layout.bounds()
        self._params = np.array(
            [grid.width, grid.height, layout.neighbour_radius, robot.cell_size,
             robot.max_speed, robot.max_angular_speed], dtype=float,
        )  # fmt: skip
        self._size, self._k, self._p = layout.size, layout.neighbours, layout.patch_radius

    def observe(
        self, ex: Executor, goals: np.ndarray, waiting: np.ndarray, num_actions: np.ndarray
    ) -> np.ndarray:
        """The observations now, a fresh ``[N, size]`` float32 array (one compiled pass).

        Args:
            ex: the execution.
            goals: ``[N, 2]`` goal cell centres, cells.
            waiting: ``[N]`` seconds each robot's next action has waited.
            num_actions: ``[N]`` ADG actions of each robot (``ex.num_actions``, cached).
        """
        w = ex.world
        status = (num_actions, ex.current, ex.released, ex.pending_dependencies, waiting,
                  ex.finished)  # fmt: skip
        out = np.empty((ex.num_robots, self._size), dtype=np.float32)
        _observe_kernel(
            w.positions, w.angles, w.speeds, w.angular_speeds, w.velocities, ex.targets,
            goals, status, self._blocked, self._params, self._k, self._p, self._low,
            self._high, out,
        )  # fmt: skip
        return out
