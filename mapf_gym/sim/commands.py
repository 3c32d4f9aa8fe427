"""Command arrays of one World control step: the limits row, input checks, offsets."""

from __future__ import annotations

import math

import numpy as np

from mapf_gym.errors import ExecutionError
from mapf_gym.robot import RobotModel

_NO_CEILING = np.zeros(0)


def command_limits(robot: RobotModel) -> np.ndarray:
    """The ``params`` row of :func:`mapf_gym.sim.kernels.limit_and_pack` for ``robot``.

    Returns:
        ``[dt s, v_max m/s, dv_up, dv_down m/s per step, w_max rad/s, dw_max rad/s per
        step]``; an unlimited angular acceleration becomes ``1e300``.
    """
    dt = robot.control_dt
    dw = robot.max_angular_acceleration * dt
    return np.array(
        [
            dt,
            robot.max_speed,
            robot.max_acceleration * dt,
            robot.max_deceleration * dt,
            robot.max_angular_speed,
            dw if math.isfinite(dw) else 1e300,
        ]
    )


def checked_commands(
    n: int, v_cmd: np.ndarray, w_cmd: np.ndarray, v_ceiling: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(v m/s [N], w rad/s [N], ceilings m/s [N] or [0])`` as float arrays.

    Raises:
        ExecutionError: if a shape is not ``(n,)`` (the ceilings may be ``None``).
    """
    v = np.asarray(v_cmd, dtype=np.float64)
    w = np.asarray(w_cmd, dtype=np.float64)
    ceil = _NO_CEILING if v_ceiling is None else np.asarray(v_ceiling, dtype=np.float64)
    if v.shape != (n,) or w.shape != (n,) or ceil.shape not in ((n,), (0,)):
        raise ExecutionError(
            f"v_cmd, w_cmd and v_ceiling must have shape ({n},), got {v.shape}, "
            f"{w.shape} and {ceil.shape}"
        )
    return v, w, ceil


def disturbance_offsets(d: tuple[np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """An uncertainty model's ``(velocity m/s [N, 2], angular rad/s [N])`` offsets as floats.

    Raises:
        ExecutionError: if a shape is wrong.
    """
    vel, ang = (np.ascontiguousarray(a, dtype=np.float64) for a in d)
    if vel.shape != (n, 2) or ang.shape != (n,):
        raise ExecutionError(f"disturbance must be [{n}, 2], [{n}]: {vel.shape}, {ang.shape}")
    return vel, ang
