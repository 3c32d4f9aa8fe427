"""Recorded robot motion, shared by the executor (which records it) and the renderers."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Robot poses sampled over time.

    Attributes:
        times: float array ``[T]`` of sample times, seconds, increasing.
        positions: float array ``[T, robots, 2]`` of disc centres (x, y), metres, in the world
            frame (cell (x, y) is centred at (x + 0.5, y + 0.5); y grows downwards).
        angles: float array ``[T, robots]`` of headings, radians (0 = +x / east, pi/2 = +y /
            south; see :mod:`mapf_gym.aliases`).
        radius: robot disc radius, metres.
        goals: int array ``[robots, 2]`` of goal cells (x, y), or ``None``.
        finished: bool array ``[T, robots]``, True once a robot has finished, or ``None``.
    """

    times: np.ndarray  # [T] s
    positions: np.ndarray  # [T, robots, 2] m
    angles: np.ndarray  # [T, robots] rad
    radius: float = 0.175
    goals: np.ndarray | None = None  # [robots, 2] cells
    finished: np.ndarray | None = None  # [T, robots] bool

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=np.float64).reshape(-1)
        p = np.asarray(self.positions, dtype=np.float32)
        a = np.asarray(self.angles, dtype=np.float32)
        if p.ndim != 3 or p.shape[0] != len(t) or p.shape[2] != 2:
            raise ValueError(f"positions must have shape [T={len(t)}, robots, 2], got {p.shape}")
        if a.shape != p.shape[:2]:
            raise ValueError(f"angles must have shape {p.shape[:2]}, got {a.shape}")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "angles", a)
        if self.finished is not None:
            f = np.asarray(self.finished, dtype=bool)
            if f.shape != p.shape[:2]:
                raise ValueError(f"finished must have shape {p.shape[:2]}, got {f.shape}")
            object.__setattr__(self, "finished", f)

    @property
    def num_robots(self) -> int:
        """Number of robots."""
        return int(self.positions.shape[1])

    @property
    def duration(self) -> float:
        """Time of the last sample, seconds."""
        return float(self.times[-1]) if len(self.times) else 0.0

    def __len__(self) -> int:
        return int(len(self.times))

    def resample(self, fps: float) -> Trajectory:
        """Poses at a fixed rate of ``fps`` samples per second (linear interpolation)."""
        if fps <= 0:
            raise ValueError(f"fps must be positive, got {fps}")
        if len(self.times) < 2:
            return self
        new_t = np.arange(self.times[0], self.times[-1] + 1e-9, 1.0 / fps)
        idx = np.clip(np.searchsorted(self.times, new_t, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[idx], self.times[idx + 1]
        w = np.clip((new_t - t0) / np.maximum(t1 - t0, 1e-12), 0.0, 1.0)[:, None]
        pos = self.positions[idx] * (1 - w[..., None]) + self.positions[idx + 1] * w[..., None]
        da = np.angle(np.exp(1j * (self.angles[idx + 1] - self.angles[idx])))
        ang = self.angles[idx] + w * da
        fin = None if self.finished is None else self.finished[idx]
        return Trajectory(new_t, pos, ang, self.radius, self.goals, fin)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Save as a compressed ``.npz`` file."""
        extra = {} if self.goals is None else {"goals": self.goals}
        if self.finished is not None:
            extra["finished"] = self.finished
        np.savez_compressed(
            path,
            times=self.times,
            positions=self.positions,
            angles=self.angles,
            radius=self.radius,
            **extra,
        )

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Load a trajectory saved by :meth:`save`."""
        with np.load(path) as data:
            return cls(
                data["times"],
                data["positions"],
                data["angles"],
                float(data["radius"]),
                data["goals"] if "goals" in data else None,
                data["finished"] if "finished" in data else None,
            )
