"""Release bookkeeping: which actions of each robot may be executed now.

An action is released once every type-2 (cross-robot) dependency of the ADG pointing into it
has been reported complete; a robot's own actions are executed in order (type-1), so it may
run through its actions up to, excluding, its first unreleased one. Completions are delivered
in batches (possibly late, to model communication latency) by a compiled kernel, so a control
step with many completions costs O(completions + successors), not a Python call per action.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def advance_released(  # pragma: no cover - compiled
    robot: int, pending: np.ndarray, released_end: np.ndarray, ends: np.ndarray
) -> bool:
    """Move ``robot``'s released prefix past every action with no unmet dependency.

    Returns whether it moved.
    """
    g = released_end[robot]
    end = ends[robot]
    start = g
    while g < end and pending[g] == 0:
        g += 1
    released_end[robot] = g
    return g != start


@njit(cache=True)
def deliver_kernel(  # pragma: no cover - compiled
    actions: np.ndarray,
    count: int,
    pending: np.ndarray,
    delivered: np.ndarray,
    succ_ptr: np.ndarray,
    succ: np.ndarray,
    robot_of: np.ndarray,
    released_end: np.ndarray,
    ends: np.ndarray,
    changed: np.ndarray,
) -> None:
    """Report ``actions[:count]`` complete; sets ``changed[r]`` for robots whose releases grew."""
    for k in range(count):
        a = actions[k]
        delivered[a] = True
        for e in range(succ_ptr[a], succ_ptr[a + 1]):
            d = succ[e]
            pending[d] -= 1
            if pending[d] == 0:
                r = robot_of[d]
                if released_end[r] == d and advance_released(r, pending, released_end, ends):
                    changed[r] = True


class ReleaseState:
    """Per-action count of unmet type-2 dependencies and per-robot released prefixes.

    Args:
        offsets: int array ``[N + 1]``: actions of robot ``i`` are ``offsets[i]:offsets[i+1]``.
        edge_src: int array ``[E]``: the action that must complete first (global index).
        edge_dst: int array ``[E]``: the action that waits for it (global, another robot).

    Attributes:
        released_end: int array ``[N]``: one past the last released action of each robot
            (global index); the robot may execute every action before it in order.
        pending: int array ``[A]``: unmet type-2 dependencies of each action.
        delivered: bool array ``[A]``: completions reported so far.

    >>> s = ReleaseState(np.array([0, 2, 3]), np.array([2]), np.array([1]))
    >>> s.released_end.tolist()
    [1, 3]
    >>> s.deliver(np.array([2])).tolist(), s.released_end.tolist()
    ([0], [2, 3])
    """

    def __init__(self, offsets: np.ndarray, edge_src: np.ndarray, edge_dst: np.ndarray):
        self.offsets = np.asarray(offsets, dtype=np.int64)
        num_actions = int(self.offsets[-1])
        src = np.asarray(edge_src, dtype=np.int64)
        dst = np.asarray(edge_dst, dtype=np.int64)
        order = np.argsort(src, kind="stable")
        self.succ = np.ascontiguousarray(dst[order])
        self.succ_ptr = np.zeros(num_actions + 1, dtype=np.int64)
        np.cumsum(np.bincount(src, minlength=num_actions), out=self.succ_ptr[1:])
        self._in_degree = np.bincount(dst, minlength=num_actions).astype(np.int64)
        self.robot_of = np.repeat(
            np.arange(len(self.offsets) - 1, dtype=np.int64), np.diff(self.offsets)
        )
        self.ends = np.ascontiguousarray(self.offsets[1:])
        self.edge_src, self.edge_dst = src, dst
        self.reset()

    def reset(self) -> None:
        """Forget every completion."""
        self.pending = self._in_degree.copy()
        self.delivered = np.zeros(len(self.pending), dtype=bool)
        self.released_end = self.offsets[:-1].copy()
        for r in range(len(self.ends)):
            advance_released(r, self.pending, self.released_end, self.ends)

    def deliver(self, actions: np.ndarray, changed: np.ndarray | None = None) -> np.ndarray:
        """Report actions complete (each at most once); returns the robots whose releases grew.

        Args:
            actions: int array of global action indices.
            changed: optional bool array ``[N]`` to mark those robots in (else a fresh one).
        """
        actions = np.ascontiguousarray(actions, dtype=np.int64)
        mark = np.zeros(len(self.ends), dtype=bool) if changed is None else changed
        before = mark.copy()
        deliver_kernel(
            actions,
            len(actions),
            self.pending,
            self.delivered,
            self.succ_ptr,
            self.succ,
            self.robot_of,
            self.released_end,
            self.ends,
            mark,
        )
        return np.flatnonzero(mark & ~before)

    def waiting_on(self, action: int) -> list[int]:
        """The undelivered actions (global indices) ``action`` still waits for."""
        srcs = self.edge_src[self.edge_dst == action]
        return [int(s) for s in srcs if not self.delivered[s]]
