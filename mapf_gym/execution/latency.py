"""Communication latency: completions that reach the other robots' releases late."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def has_latency(model: Any) -> bool:
    """Whether an uncertainty model delays releases (a latency model, or a custom one)."""
    from mapf_gym.sim import uncertainty as u

    if model is None:
        return False
    if isinstance(model, u.Composite):
        return any(has_latency(p) for p in model.parts)
    if isinstance(model, u.CommunicationLatency):
        return model.mean > 0 or model.jitter > 0
    return type(model).release_delay is not u.Uncertainty.release_delay


class LatencyQueue:
    """Completed actions waiting for their communication latency to pass.

    Args:
        model: the uncertainty model whose ``release_delay(n)`` gives the latencies, seconds.
    """

    def __init__(self, model: Any):
        self.model = model
        self.clear()

    def clear(self) -> None:
        """Drop every pending completion."""
        self._due = np.zeros(0)
        self._act = np.zeros(0, dtype=np.int64)
        self._next = math.inf

    def __len__(self) -> int:
        return int(len(self._act))

    def push(self, time: float, actions: np.ndarray) -> None:
        """Queue ``actions`` completed at ``time`` (s), each delayed by a drawn latency."""
        delay = np.asarray(self.model.release_delay(len(actions)), dtype=np.float64)
        self._due = np.concatenate([self._due, time + np.maximum(delay, 0.0)])
        self._act = np.concatenate([self._act, np.asarray(actions, dtype=np.int64)])
        self._next = float(self._due.min())

    def pop_due(self, time: float) -> np.ndarray | None:
        """The queued actions whose latency has passed at ``time`` (s), or ``None``."""
        if time + 1e-9 < self._next:
            return None
        due = self._due <= time + 1e-9
        acts = np.ascontiguousarray(self._act[due])
        self._due, self._act = self._due[~due], self._act[~due]
        self._next = float(self._due.min()) if len(self._due) else math.inf
        return acts
