"""Motion primitives of the kinodynamic MAPF model, with durations from :class:`RobotModel`.

A robot plans between *stationary* states ``(cell, heading)``. From a stationary state it can

* turn in place by 90 degrees (left or right) or 180 degrees, taking
  ``RobotModel.quarter_turns_time(1)`` or ``(2)`` seconds (3 s and 6 s for the default robot);
* drive straight ahead, rest to rest, over ``n >= 1`` cells, up to the free run ahead (and an
  optional cap ``max_cells``), taking ``RobotModel.straight_time(n * cell_size)`` seconds
  (7.25 s for three 1 m cells with the default robot). The robot's centre passes the centre
  of the ``j``-th cell of the move ``RobotModel.straight_time_at(j * cell_size, n * cell_size)``
  seconds after it starts (:attr:`MotionPrimitives.tau`).

Every number comes from the :class:`~mapf_gym.robot.RobotModel`, so changing the robot
changes every duration with no other change. This module also computes the exact free-space
cost-to-go over these primitives (the SIPP heuristic: a backward Dijkstra per goal, numba)
and, per robot, the earliest time it can reach the centre of a neighbouring cell (used to
keep other robots off its start cell until then).

>>> from mapf_gym.maps import GridMap
>>> prims = MotionPrimitives(GridMap.from_ascii('....'))
>>> round(prims.move_time(3), 3), prims.turn_time(1), prims.turn_time(2)
(7.25, 3.0, 6.0)
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.planners.heap import heap_pop as _pop
from mapf_gym.planners.heap import heap_push as _push
from mapf_gym.robot import RobotModel


def free_runs(free: np.ndarray, max_cells: int | None = None) -> np.ndarray:
    """Number of free cells straight ahead of each (cell, heading), capped at ``max_cells``.

    Args:
        free: bool ``[H, W]`` (``free[y, x]``).
        max_cells: largest number of cells of one straight move (``None``: no cap).

    Returns:
        int64 ``[H * W * 4]``, index ``(y * W + x) * 4 + heading`` (0 N, 1 E, 2 S, 3 W); 0 for
        blocked cells.

    >>> free_runs(np.array([[True, True, False, True]])).reshape(4, 4)[:, 1].tolist()
    [1, 0, 0, 0]
    """
    free = np.asarray(free, dtype=bool)
    h, w = free.shape
    run = np.zeros((h, w, 4), dtype=np.int64)
    f = free.astype(np.int64)
    # north: cells above (y - 1, y - 2, ...); computed row by row from the top
    for y in range(1, h):
        run[y, :, 0] = np.where(free[y - 1], run[y - 1, :, 0] + 1, 0)
    for y in range(h - 2, -1, -1):
        run[y, :, 2] = np.where(free[y + 1], run[y + 1, :, 2] + 1, 0)
    for x in range(w - 2, -1, -1):
        run[:, x, 1] = np.where(free[:, x + 1], run[:, x + 1, 1] + 1, 0)
    for x in range(1, w):
        run[:, x, 3] = np.where(free[:, x - 1], run[:, x - 1, 3] + 1, 0)
    run *= f[:, :, None]
    if max_cells is not None:
        run = np.minimum(run, int(max_cells))
    return run.reshape(-1)


@nb.njit(cache=True)
def _backward_dijkstra(goal, width, run_back, tau_end, turn1, turn2):  # pragma: no cover
    """Exact cost-to-go (s) to ``goal`` (any final heading) from every (cell, heading).

    ``run_back[s]`` is the free run behind state ``s`` (cells a robot could start a straight
    move from and end at ``s``'s cell with ``s``'s heading).
    """
    ns = run_back.shape[0]
    dist = np.full(ns, np.inf)
    done = np.zeros(ns, np.bool_)
    cap = 1 << 12
    hk = np.empty(cap, np.float64)
    hn = np.empty(cap, np.int64)
    size = 0
    steps = np.array([-width, 1, width, -1], np.int64)
    for h in range(4):
        s = goal * 4 + h
        dist[s] = 0.0
        hk[size] = 0.0
        hn[size] = s
        size += 1
    while size > 0:
        key = hk[0]
        s = _pop(hk, hn, size)
        size -= 1
        if done[s] or key > dist[s]:
            continue
        done[s] = True
        c = s // 4
        h = s % 4
        d = dist[s]
        # predecessors: turns at the same cell, straight moves ending here with heading h
        npred = 3 + run_back[s]
        for p in range(npred):
            if p < 3:
                q = p + 1
                sp = c * 4 + (h + q) % 4
                cost = turn2 if q == 2 else turn1
            else:
                n = p - 2
                sp = (c - n * steps[h]) * 4 + h
                if done[sp]:
                    # sp already relaxed every state behind it, each for less than this move
                    break
                cost = tau_end[n]
            nd = d + cost
            if nd < dist[sp]:
                dist[sp] = nd
                if size == hk.shape[0]:
                    a = np.empty(2 * size, np.float64)
                    a[:size] = hk
                    hk = a
                    b = np.empty(2 * size, np.int64)
                    b[:size] = hn
                    hn = b
                _push(hk, hn, size, nd, sp)
                size += 1
    return dist


class MotionPrimitives:
    """Durations, free runs and cost-to-go tables of the kinodynamic model on one map.

    Args:
        grid: the map.
        robot: the robot model (default :class:`RobotModel`).
        max_cells: cap on the cells of one straight move (``None``: the free run ahead).

    Attributes:
        tau: float64 ``[L + 1, L + 1]``: ``tau[n, j]`` is the time (s) after the start of an
            ``n``-cell straight move at which the robot's centre passes the ``j``-th cell's
            centre (``tau[n, 0] = 0``, ``tau[n, n]`` = the move's duration).
        run: int64 ``[cells * 4]`` free run ahead of each (cell, heading), capped.
        turn1: 90-degree turn duration (s). turn2: 180-degree turn duration (s).
    """

    def __init__(
        self, grid: GridMap, robot: RobotModel | None = None, max_cells: int | None = None
    ):
        self.check_max_cells(max_cells)
        self.grid = grid
        self.robot = RobotModel() if robot is None else robot
        self.max_cells = None if max_cells is None else int(max_cells)
        self.width = grid.width
        self.run = free_runs(grid.free, self.max_cells)
        self.run_back = self._runs_behind()
        longest = max(int(self.run.max(initial=0)), 1)
        size = self.robot.cell_size
        self.tau = np.zeros((longest + 1, longest + 1), dtype=np.float64)
        for n in range(1, longest + 1):
            for j in range(1, n + 1):
                self.tau[n, j] = self.robot.straight_time_at(j * size, n * size)
        self.stable = self._stable_cells()
        self.tau_end = np.array([self.tau[n, n] for n in range(longest + 1)], dtype=np.float64)
        self.turn1 = float(self.robot.quarter_turns_time(1))
        self.turn2 = float(self.robot.quarter_turns_time(2))
        self._dist: dict[int, np.ndarray] = {}
        self.max_cached_goals = 1024

    def _stable_cells(self) -> np.ndarray:
        """Per move length ``n``, how many leading cells keep their timing in longer moves.

        ``stable[n] = s`` means cells ``1..s`` of an ``n``-cell move have the same occupancy
        windows (``tau[., j - 1]`` to ``tau[., j + 1]``) in every longer move: before the
        robot starts to brake its motion does not depend on the move's length, so a cell
        that fits for one length fits for every longer one with the same departure.
        """
        tau = self.tau
        longest = tau.shape[0] - 1
        stable = np.zeros(longest + 1, dtype=np.int64)
        for n in range(1, longest + 1):
            same = np.all(tau[n:, : n + 1] == tau[n, : n + 1], axis=0)  # times 0..n
            j = 0
            while j + 1 <= n - 1 and same[j] and same[j + 2]:
                j += 1
            stable[n] = j
        # nondecreasing in n (lowering an entry is always safe)
        return np.minimum.accumulate(stable[::-1])[::-1].copy()

    @staticmethod
    def check_max_cells(max_cells: int | None) -> None:
        """Raise :class:`ConfigError` unless ``max_cells`` is ``None`` or an integer >= 1."""
        ok = max_cells is None or (
            isinstance(max_cells, (int, np.integer)) and not isinstance(max_cells, bool)
            and max_cells >= 1
        )  # fmt: skip
        if not ok:
            raise ConfigError(f"max_cells must be an integer >= 1 or None, got {max_cells!r}")

    def _runs_behind(self) -> np.ndarray:
        """Free run behind each (cell, heading): the run ahead of the opposite heading."""
        run = self.run.reshape(-1, 4)
        return run[:, [2, 3, 0, 1]].reshape(-1).copy()

    def move_time(self, cells: int) -> float:
        """Duration (s) of a rest-to-rest straight move over ``cells`` cells."""
        return float(self.robot.straight_time(cells * self.robot.cell_size))

    def turn_time(self, quarters: int) -> float:
        """Duration (s) of an in-place turn by ``quarters`` (1, 2 or 3) x 90 degrees."""
        return self.turn2 if quarters % 4 == 2 else self.turn1 if quarters % 4 else 0.0

    def cost_to_go(self, goal: int) -> np.ndarray:
        """Exact free-space time (s) to ``goal`` (flat cell) from every (cell, heading).

        float64 ``[cells * 4]`` (``inf`` where the goal cannot be reached); cached per goal
        (up to :attr:`max_cached_goals` tables, 32 bytes per cell each).
        """
        dist = self._dist.get(goal)
        if dist is None and not self.grid.free.reshape(-1)[goal]:
            dist = np.full(len(self.run), np.inf)
        if dist is None:
            dist = _backward_dijkstra(
                np.int64(goal), np.int64(self.width), self.run_back, self.tau_end,
                self.turn1, self.turn2,
            )  # fmt: skip
            if len(self._dist) >= self.max_cached_goals:
                self._dist.clear()
            self._dist[goal] = dist
        return dist

    def exit_time(self, cell: int, heading: int) -> float:
        """Earliest time (s) at which a robot at rest reaches a neighbouring cell's centre.

        The robot starts at ``cell`` facing ``heading``; ``inf`` when every neighbour is blocked.
        """
        best = math.inf
        for h in range(4):
            n = int(self.run[cell * 4 + h])
            if n == 0:
                continue
            q = (h - heading) % 4
            first = float(np.min(self.tau[1 : n + 1, 1]))
            best = min(best, self.turn_time(q) + first)
        return best
