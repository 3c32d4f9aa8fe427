"""Trajectory recording for the executor: robot poses sampled at a fixed simulated rate."""

from __future__ import annotations

import numpy as np

from mapf_gym.sim.trajectory import Trajectory


class TrajectoryRecorder:
    """Samples positions, angles and finished flags every ``1 / rate`` simulated seconds.

    Args:
        rate: samples per simulated second.
        radius: robot disc radius, metres (stored in the trajectory).
        goals: ``[N, 2]`` goal cells (x, y), stored in the trajectory.
    """

    def __init__(self, rate: float, radius: float, goals: np.ndarray):
        self.rate, self.radius, self.goals = float(rate), float(radius), goals
        self.clear()

    def clear(self) -> None:
        """Forget every sample."""
        self._samples: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self._next = 0.0

    def sample(
        self,
        time: float,
        positions: np.ndarray,
        angles: np.ndarray,
        finished: np.ndarray,
        force: bool = False,
    ) -> None:
        """Keep a sample at ``time`` (s) if one is due (or ``force``) and none exists there."""
        if not force and time + 1e-9 < self._next:
            return
        if self._samples and time <= self._samples[-1][0] + 1e-12:
            return
        self._samples.append(
            (
                time,
                np.array(positions, dtype=np.float32),
                np.array(angles, dtype=np.float32),
                np.array(finished, bool),
            )
        )
        self._next = time + 1.0 / self.rate

    def trajectory(self) -> Trajectory | None:
        """The samples as a :class:`~mapf_gym.sim.trajectory.Trajectory` (``None`` if none)."""
        if not self._samples:
            return None
        s = self._samples
        return Trajectory(
            np.array([x[0] for x in s]),
            np.stack([x[1] for x in s]),
            np.stack([x[2] for x in s]),
            self.radius,
            self.goals,
            np.stack([x[3] for x in s]),
        )
