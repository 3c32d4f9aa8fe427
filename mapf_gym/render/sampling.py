"""Sampling a :class:`~mapf_gym.sim.trajectory.Trajectory` at the frame times of an export."""

from __future__ import annotations

import math

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.sim.trajectory import Trajectory


def frame_times(start: float, end: float, step: float) -> np.ndarray:
    """Times ``start, start + step, ...`` up to ``end``, always ending exactly at ``end``.

    Args:
        start: first time, seconds.
        end: last time, seconds (``>= start``).
        step: spacing, seconds (> 0).

    >>> frame_times(0.0, 1.0, 0.4).tolist()
    [0.0, 0.4, 0.8, 1.0]
    >>> frame_times(2.0, 2.0, 0.1).tolist()
    [2.0]
    """
    if not (math.isfinite(step) and step > 0):
        raise ConfigError(f"frame step must be a positive number of seconds, got {step}")
    count = int(math.floor((end - start) / step + 1e-9)) + 1
    times = start + step * np.arange(count, dtype=np.float64)
    if end - times[-1] > 1e-9 * max(1.0, abs(end)):
        times = np.append(times, end)
    return times


def sample(traj: Trajectory, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Poses of ``traj`` at ``times`` (linear interpolation, shortest-way angle blending).

    Args:
        traj: the recorded trajectory (at least one sample).
        times: ``[F]`` query times, seconds; clamped to the recorded span.

    Returns:
        positions ``[F, robots, 2]`` float32 metres, angles ``[F, robots]`` float32 radians,
        finished ``[F, robots]`` bool (the flag of the last sample at or before each time;
        all False when the trajectory has none).

    Raises:
        ConfigError: on an empty trajectory or non-finite poses (naming robot and time).
    """
    if len(traj) == 0:
        raise ConfigError("cannot render an empty trajectory (no samples)")
    bad = ~(np.isfinite(traj.positions).all(axis=2) & np.isfinite(traj.angles))
    if bad.any():
        k, i = np.argwhere(bad)[0]
        raise ConfigError(f"robot {i} has a non-finite pose at t={traj.times[k]:.3f} s")
    t = np.asarray(times, dtype=np.float64)
    n = traj.num_robots
    if len(traj) == 1:
        idx = np.zeros(len(t), dtype=np.int64)
        pos = np.broadcast_to(traj.positions[:1], (len(t), n, 2)).copy()
        ang = np.broadcast_to(traj.angles[:1], (len(t), n)).copy()
    else:
        tt = traj.times
        idx = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2)
        w = np.clip((t - tt[idx]) / np.maximum(tt[idx + 1] - tt[idx], 1e-12), 0.0, 1.0)
        w = w.astype(np.float32)[:, None]
        p0, p1 = traj.positions[idx], traj.positions[idx + 1]
        pos = p0 + (p1 - p0) * w[..., None]
        a0 = traj.angles[idx]
        da = np.angle(np.exp(1j * (traj.angles[idx + 1] - a0))).astype(np.float32)
        ang = a0 + w * da
        # At or past a sample time, use that sample's flag (not the previous one's).
        idx = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 1)
    if traj.finished is None:
        fin = np.zeros((len(t), n), dtype=bool)
    else:
        fin = traj.finished[idx]
    return pos.astype(np.float32), ang.astype(np.float32), fin
