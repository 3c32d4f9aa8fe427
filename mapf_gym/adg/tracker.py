"""Execution bookkeeping on an ADG: which actions each robot may execute now.

Per robot the tracker keeps the index of its next action and its *frontier*: the first action
at or after the next one that still waits on a type-2 dependency. The actions
``[next_action, frontier)`` are released: they may be executed in type-1 order without
further checks. Completing an action decrements the pending type-2 count of its successors
and advances a successor robot's frontier when it unblocks, in O(out-degree) amortised.

The inner loop uses plain Python lists (faster than numpy scalar access); the numpy arrays
``next_action`` and ``frontier`` are kept current for vectorised reads by executors.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.errors import ExecutionError

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.graph import ADG


class ADGTracker:
    """Execution state of one run over an :class:`~mapf_gym.adg.ADG`.

    Attributes:
        adg: the graph.
        next_action: int ``[N]``: local index of each robot's first incomplete action.
        frontier: int ``[N]``: local index of each robot's first action that still waits on
            another robot (its number of actions when none does).
        num_completed: actions completed so far.

    >>> from mapf_gym.adg import build_adg
    >>> from mapf_gym.maps import GridMap, Instance
    >>> from mapf_gym.plan import Plan
    >>> inst = Instance(GridMap.from_ascii("..."), [(0, 0), (1, 0)], [(1, 0), (2, 0)], [1, 1])
    >>> tr = build_adg(Plan.from_cell_paths([[(0, 0), (1, 0)], [(1, 0), (2, 0)]]), inst).tracker()
    >>> tr.released(0), tr.released(1)
    (range(0, 1), range(0, 2))
    >>> tr.complete(1, 0); tr.released(0)
    range(0, 2)
    """

    def __init__(self, adg: ADG):
        self.adg = adg
        offsets, robot, out_ptr, out, indeg, in_ptr, in_src = adg._tracker_lists()
        self._off = offsets
        self._robot = robot
        self._out_ptr = out_ptr
        self._out = out
        self._in_ptr = in_ptr
        self._in_src = in_src
        self._pending = list(indeg)
        n = self._n = adg.num_robots
        self._next = offsets[:n]  # global index of each robot's next action
        self._front = [self._scan(offsets[r], offsets[r + 1]) for r in range(n)]
        self.next_action = np.zeros(n, dtype=np.int64)
        self.frontier = np.array(self._front, dtype=np.int64) - np.asarray(offsets[:n], np.int64)
        self.num_completed = 0
        self._total = adg.num_actions

    def _scan(self, g: int, end: int) -> int:
        pending = self._pending
        while g < end and pending[g] == 0:
            g += 1
        return g

    def released(self, robot: int) -> range:
        """Local indices ``[next_action, frontier)`` of the robot's released actions."""
        if not 0 <= robot < self._n:
            raise ExecutionError(f"robot {robot} does not exist (the ADG has {self._n} robots)")
        base = self._off[robot]
        return range(self._next[robot] - base, self._front[robot] - base)

    def complete(self, robot: int, action: int) -> None:
        """Mark local action ``action`` of ``robot`` complete; O(out-degree).

        Raises:
            ExecutionError: ``action`` is not the robot's next action, or it is not released
                (it still waits on another robot), or the robot has no actions left.
        """
        if not 0 <= robot < self._n:
            raise ExecutionError(self._why_not(robot, action))
        g = self._next[robot]
        base = self._off[robot]
        if g - base != action or g >= self._front[robot]:
            raise ExecutionError(self._why_not(robot, action))
        self._next[robot] = g + 1
        self.next_action[robot] = g + 1 - base
        self.num_completed += 1
        out_ptr = self._out_ptr
        if out_ptr[g] == out_ptr[g + 1]:
            return
        pending, out, rob = self._pending, self._out, self._robot
        front, off = self._front, self._off
        for k in range(out_ptr[g], out_ptr[g + 1]):
            s = out[k]
            pending[s] -= 1
            if pending[s] == 0:
                r = rob[s]
                if front[r] == s:
                    end = off[r + 1]
                    s += 1
                    while s < end and pending[s] == 0:
                        s += 1
                    front[r] = s
                    self.frontier[r] = s - off[r]

    def _why_not(self, robot: int, action: int) -> str:
        if not 0 <= robot < self.adg.num_robots:
            return f"robot {robot} does not exist (the ADG has {self.adg.num_robots} robots)"
        nxt = self._next[robot] - self._off[robot]
        count = self._off[robot + 1] - self._off[robot]
        if nxt >= count:
            return f"robot {robot} has completed all its {count} actions; cannot complete {action}"
        if action != nxt:
            return f"robot {robot}: completed action {action}, but its next action is {nxt}"
        waits = ", ".join(f"robot {r} action {a}" for r, a in self.waiting_on(robot))
        return f"robot {robot}: action {action} is not released; it waits on {waits}"

    @property
    def done(self) -> bool:
        """Whether every action of every robot is complete."""
        return self.num_completed == self._total

    def robot_done(self, robot: int) -> bool:
        """Whether ``robot`` has completed all its actions."""
        return self._next[robot] == self._off[robot + 1]

    def waiting_on(self, robot: int) -> list[tuple[int, int]]:
        """Incomplete type-2 dependencies ``(robot, local action)`` of the robot's frontier."""
        g = self._front[robot]
        if g >= self._off[robot + 1]:
            return []
        out = []
        for k in range(self._in_ptr[g], self._in_ptr[g + 1]):
            s = self._in_src[k]
            r = self._robot[s]
            if self._next[r] <= s:
                out.append((r, s - self._off[r]))
        return out

    def blocked_robots(self) -> np.ndarray:
        """Robots (int ``[k]``) with actions left but none released (waiting on others)."""
        counts = np.diff(np.asarray(self._off, dtype=np.int64))
        return np.flatnonzero((self.frontier == self.next_action) & (self.next_action < counts))

    def copy(self) -> ADGTracker:
        """An independent copy of the current state."""
        new = object.__new__(ADGTracker)
        new.__dict__.update(self.__dict__)
        new._pending = list(self._pending)
        new._next = list(self._next)
        new._front = list(self._front)
        new.next_action = self.next_action.copy()
        new.frontier = self.frontier.copy()
        return new
