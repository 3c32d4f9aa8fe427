"""Vectorised release bookkeeping: which actions of each robot may be executed now.

An action is released once every cross-robot dependency of the ADG pointing into it has
been reported complete (an action of one robot that must happen before it); a robot's own
actions are executed in order, so a robot may run through its actions up to, excluding, its
first unreleased one. Completions are delivered in batches (possibly late, to model
communication latency) and the per-robot released prefix is advanced with numpy, so a
control step with many completions costs a handful of array operations, not a Python call
per action.
"""

from __future__ import annotations

import numpy as np


class ReleaseState:
    """Per-action count of unmet cross-robot dependencies and per-robot released prefixes.

    Args:
        offsets: int array ``[N + 1]``: actions of robot ``i`` are ``offsets[i]:offsets[i+1]``.
        edge_src: int array ``[E]``: the action that must complete first (global index).
        edge_dst: int array ``[E]``: the action that waits for it (global index, another robot).

    Attributes:
        released_end: int array ``[N]``: one past the last released action of each robot
            (global index); the robot may execute every action before it in order.
        delivered: bool array ``[A]``: completions reported so far.
    """

    def __init__(self, offsets: np.ndarray, edge_src: np.ndarray, edge_dst: np.ndarray):
        self.offsets = np.asarray(offsets, dtype=np.int64)
        num_actions = int(self.offsets[-1])
        src = np.asarray(edge_src, dtype=np.int64)
        dst = np.asarray(edge_dst, dtype=np.int64)
        order = np.argsort(src, kind="stable")
        self._succ = dst[order]
        self._succ_ptr = np.zeros(num_actions + 1, dtype=np.int64)
        np.cumsum(np.bincount(src, minlength=num_actions), out=self._succ_ptr[1:])
        self._in_degree = np.bincount(dst, minlength=num_actions).astype(np.int64)
        self._robot = np.repeat(
            np.arange(len(self.offsets) - 1, dtype=np.int64), np.diff(self.offsets)
        )
        self._ends = self.offsets[1:]
        self.edge_src, self.edge_dst = src, dst
        self.reset()

    def reset(self) -> None:
        """Forget every completion."""
        self.pending = self._in_degree.copy()
        self.delivered = np.zeros(len(self.pending), dtype=bool)
        self.released_end = self.offsets[:-1].copy()
        self._advance(np.arange(len(self._ends), dtype=np.int64))

    def deliver(self, actions: np.ndarray) -> np.ndarray:
        """Report actions complete; returns the robots whose released prefix grew.

        Args:
            actions: int array of global action indices, each delivered at most once.
        """
        actions = np.asarray(actions, dtype=np.int64)
        if len(actions) == 0:
            return np.zeros(0, dtype=np.int64)
        self.delivered[actions] = True
        starts, stops = self._succ_ptr[actions], self._succ_ptr[actions + 1]
        counts = stops - starts
        total = int(counts.sum())
        if total == 0:
            return np.zeros(0, dtype=np.int64)
        rel = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
        dst = self._succ[np.repeat(starts, counts) + rel]
        np.subtract.at(self.pending, dst, 1)
        robots = self._robot[dst]
        blocked_at = self.released_end[robots] == dst
        robots = np.unique(robots[blocked_at])
        if not len(robots):
            return robots
        before = self.released_end[robots]
        self._advance(robots)
        return robots[self.released_end[robots] > before]

    def _advance(self, robots: np.ndarray, window: int = 32) -> None:
        """Move the released prefix of ``robots`` past every action with no unmet dependency."""
        num_actions = len(self.pending)
        if num_actions == 0:
            return
        steps = np.arange(window, dtype=np.int64)
        idx = robots
        while len(idx):
            rel = self.released_end[idx]
            ends = self._ends[idx]
            win = rel[:, None] + steps
            inside = win < ends[:, None]
            blocked = ~inside | (self.pending[np.minimum(win, num_actions - 1)] > 0)
            first = np.where(blocked.any(axis=1), blocked.argmax(axis=1), window)
            self.released_end[idx] = rel + first
            idx = idx[first == window]

    def waiting_on(self, action: int) -> list[int]:
        """The undelivered actions (global indices) ``action`` still waits for."""
        srcs = self.edge_src[self.edge_dst == action]
        return [int(s) for s in srcs if not self.delivered[s]]
