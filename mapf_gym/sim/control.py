"""Per-robot motion control: heading PID and speed/position loops, vectorised over robots.

:class:`MotionController` turns a per-robot *mode* and target into forward-speed and turn-rate
commands for :meth:`mapf_gym.sim.World.step`. All robots are handled in one compiled (numba)
loop (:mod:`mapf_gym.sim.control_kernels`), so a control step for 1000 robots costs
microseconds.

Modes (``int8`` per robot, :class:`~mapf_gym.sim.modes.ControlMode`):
    * ``HOLD`` (0): brake to rest (at the deceleration limit) and hold the heading the
      robot had when it entered HOLD.
    * ``TURN`` (1): brake to rest and rotate in place to ``target_angle`` (rad).
    * ``DRIVE`` (2): drive forward along the line towards ``target_pos`` (m) and come to
      rest exactly on it. A robot facing more than ``drive_alignment`` away from the line
      first turns in place. A robot at rest that can make no more progress along its line
      (pushed off it, or past the target) starts a new line from where it is, so DRIVE
      always ends at the target. The speed reference is the largest speed from which the robot can
      still stop at the target with the deceleration limit, ``min(v_max, position_kp * r,
      sqrt(2 b r))`` in its discrete-time form, where ``r`` is the remaining along-track
      distance. Moving the target further along the same line while driving just raises the
      reference: the robot keeps moving without stopping.

Loops (gains from :class:`mapf_gym.robot.RobotModel`):
    * Heading PID ``w = kp e + ki int(e) + kd de/dt`` on the wrapped heading error ``e`` (rad).
      The output never crosses the reference within one control step (``|w| dt <= |e|``) and,
      with a finite angular acceleration limit, never exceeds the rate from which the robot can
      still stop at the reference. So the loop cannot overshoot or oscillate, whatever the
      gains. With ``kp = control_rate`` (the default at 10 Hz) it is deadbeat.
    * Speed PID on ``v_ref - v``: the PID gives an acceleration (m/s^2) that is integrated into
      the speed command. The reference is a hard ceiling: above it the command is the
      reference itself (braking at the limit, so DRIVE never overshoots a target whatever the
      gains or the control rate); below it the PID accelerates towards it without crossing it.
      With ``speed_kp = control_rate`` (the default at 10 Hz) the loop is deadbeat.
    * Cross-track correction in DRIVE (pure pursuit): the heading reference is the line
      direction minus ``atan(e_lat / L)`` (``e_lat`` the signed lateral offset from the line,
      m), aiming at the point of the line a look-ahead ``L = min(1 / lateral_kp, r)`` ahead:
      ``lateral_kp`` per metre far from the target, the target itself on the final approach,
      so lateral drift (e.g. from :class:`~mapf_gym.sim.uncertainty.ActuationDisturbance`)
      is gone when the robot arrives. The offset is faded in with speed (full from a fifth
      of ``max_speed``), so a robot at rest never rotates to correct it, and kept within
      0.8 ``drive_alignment``, so a driving robot never stops to turn for it.
      ``lateral_kp = 0`` disables it.

The World enforces the hard speed, acceleration and turn-rate limits afterwards; the
controller only makes sure it never *needs* to be clipped on the way into a target.

A :class:`~mapf_gym.sim.control_law.ControlLaw` (``law=``) changes the shape of the loops:
the TURN-mode heading gains and guard, an actuator lag on the turn rate, the stopping curve
and the speed tracking. The default :data:`~mapf_gym.sim.control_law.IDEAL_LAW` is the
behaviour described above; :data:`~mapf_gym.sim.control_law.TESTBED_LAW` is SMART's.
"""

from __future__ import annotations

import math

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.robot import RobotModel
from mapf_gym.sim.control_kernels import DRIVE, HOLD, command_kernel
from mapf_gym.sim.control_law import IDEAL_LAW, ControlLaw

_NO_MODE = -1  # previous mode before the first command: forces a fresh start


class MotionController:
    """Heading and speed/position control for ``num_robots`` robots (vectorised).

    Args:
        robot: the robot model (limits, gains, tolerances, control rate).
        num_robots: number of robots.
        law: the shape of the loops (default :data:`~mapf_gym.sim.control_law.IDEAL_LAW`).

    Example:
        >>> import numpy as np
        >>> ctrl = MotionController(RobotModel(), 2)
        >>> v, w = ctrl.command(np.array([[0.5, 0.5], [2.5, 0.5]]), np.zeros(2), np.zeros(2),
        ...                     np.array([DRIVE, HOLD], dtype=np.int8),
        ...                     np.array([[1.5, 0.5], [0.0, 0.0]]), np.zeros(2))
        >>> v.round(3).tolist(), w.tolist()
        ([0.5, 0.0], [0.0, 0.0])
    """

    def __init__(self, robot: RobotModel, num_robots: int, law: ControlLaw = IDEAL_LAW):
        if int(num_robots) < 0:
            raise ConfigError(f"num_robots must be >= 0, got {num_robots}")
        if not isinstance(law, ControlLaw):
            raise ConfigError(f"law must be a ControlLaw, got {type(law).__name__}")
        self.robot = robot
        self.law = law
        self.num_robots = int(num_robots)
        r = robot
        tkp, tki, tkd, skp, skd = law.gains(robot)
        self._params = np.array(
            [
                r.control_dt,
                r.max_speed,
                r.max_deceleration,
                r.max_angular_speed,
                r.max_angular_acceleration,
                r.heading_kp,
                r.heading_ki,
                r.heading_kd,
                skp,
                r.speed_ki,
                skd,
                r.position_kp,
                r.lateral_kp,
                r.position_tolerance,
                r.rest_speed,
                r.drive_alignment,
                tkp,
                tki,
                tkd,
                float(law.turn_guard),
                law.turn_rate_lag,
                law.stop_margin,
                float(law.speed_pd),
                r.max_acceleration,
            ],
            dtype=np.float64,
        )
        n = self.num_robots
        self._v = np.zeros(n)
        self._w = np.zeros(n)
        self._ceil = np.zeros(n)
        self.reset()

    def reset(self) -> None:
        """Forget all loop state (integrators, held headings, drive lines)."""
        n = self.num_robots
        self._prev_mode = np.full(n, _NO_MODE, dtype=np.int8)
        self._hold = np.zeros(n)
        self._line = np.zeros(n)
        self._unit = np.zeros((n, 2))
        self._last_target = np.zeros((n, 2))
        self._h_int = np.zeros(n)
        self._h_prev = np.zeros(n)
        self._s_int = np.zeros(n)
        self._s_prev = np.zeros(n)
        self._w_last = np.zeros(n)
        self._v_mem = np.zeros(n)

    def command(
        self,
        positions: np.ndarray,
        angles: np.ndarray,
        speeds: np.ndarray,
        mode: np.ndarray,
        target_pos: np.ndarray,
        target_angle: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Speed and turn-rate commands for one control step.

        Args:
            positions: ``[N, 2]`` disc centres, metres.
            angles: ``[N]`` headings, radians.
            speeds: ``[N]`` current forward speeds, m/s (``World.speeds``).
            mode: ``[N]`` int8 of :data:`HOLD`, :data:`TURN`, :data:`DRIVE`.
            target_pos: ``[N, 2]`` drive targets, metres (read for DRIVE robots only).
            target_angle: ``[N]`` turn targets, radians (read for TURN robots only).

        Returns:
            ``(v_cmd, w_cmd)``: ``[N]`` forward speeds (m/s) and turn rates (rad/s). The arrays
            are reused by the next call; copy them to keep them.

        Raises:
            ConfigError: on wrong shapes or unknown modes (naming the first robot at fault).
        """
        n = self.num_robots
        pos = _as(positions, (n, 2), "positions")
        tpos = _as(target_pos, (n, 2), "target_pos")
        ang = _as(angles, (n,), "angles")
        spd = _as(speeds, (n,), "speeds")
        tang = _as(target_angle, (n,), "target_angle")
        m = np.asarray(mode)
        if m.shape != (n,):
            raise ConfigError(f"mode must have shape ({n},), got {m.shape}")
        if m.dtype != np.int8:
            if m.size and (m.min() < HOLD or m.max() > DRIVE):
                i = int(np.argmax((m < HOLD) | (m > DRIVE)))
                raise ConfigError(f"robot {i}: unknown mode {m[i]} (HOLD=0, TURN=1, DRIVE=2)")
            m = m.astype(np.int8)
        bad = command_kernel(
            pos, ang, spd, m, tpos, tang, self._prev_mode, self._hold, self._line, self._unit,
            self._last_target, self._h_int, self._h_prev, self._s_int, self._s_prev,
            self._w_last, self._v_mem, self._params, self._v, self._w, self._ceil,
        )  # fmt: skip
        if bad >= 0:
            raise ConfigError(f"robot {bad}: unknown mode {m[bad]} (HOLD=0, TURN=1, DRIVE=2)")
        return self._v, self._w

    @property
    def speed_ceiling(self) -> np.ndarray:
        """``[N]`` hard forward-speed ceilings (m/s) of the last :meth:`command` call.

        The speed reference of each robot: in DRIVE the stopping curve towards its target
        (``min(v_max, position_kp r, sqrt(2 b r))`` in discrete-time form, lowered while
        misaligned), 0 in HOLD and TURN. A robot whose actual forward speed never exceeds it
        can always stop at its target within the deceleration limit, so pass it to
        :meth:`mapf_gym.sim.World.step` (``v_ceiling=``) to keep that guarantee under speed
        noise and actuation disturbance. The commands never exceed it. The array is reused by
        the next call.
        """
        return self._ceil

    def at_target(
        self, positions: np.ndarray, speeds: np.ndarray, target_pos: np.ndarray
    ) -> np.ndarray:
        """``[N]`` bool: within ``position_tolerance`` (m) of the target and at rest.

        At rest means ``speed <= rest_speed`` (m/s).
        """
        d = np.asarray(positions, dtype=np.float64) - np.asarray(target_pos, dtype=np.float64)
        tol = self.robot.position_tolerance
        near = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] <= tol * tol
        return near & (np.asarray(speeds) <= self.robot.rest_speed)

    def turned(
        self, angles: np.ndarray, angular_speeds: np.ndarray, target_angle: np.ndarray
    ) -> np.ndarray:
        """``[N]`` bool: heading within ``heading_tolerance`` of the target, able to stay there.

        The robot counts as turned when ``|error| + w^2 / (2 alpha) <= heading_tolerance``:
        it can stop rotating (with the angular acceleration limit ``alpha``) without leaving the
        tolerance. With the default ``alpha = inf`` this is just ``|error| <= tolerance``.
        """
        diff = np.asarray(target_angle, dtype=np.float64) - np.asarray(angles, dtype=np.float64)
        err = np.abs(np.remainder(diff + math.pi, 2.0 * math.pi) - math.pi)
        alpha = self.robot.max_angular_acceleration
        if math.isfinite(alpha):
            w = np.asarray(angular_speeds, dtype=np.float64)
            err = err + w * w / (2.0 * alpha)
        return err <= self.robot.heading_tolerance


def _as(a: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    """``a`` as a C-contiguous float64 array of ``shape`` (no copy when it already is one)."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != shape:
        raise ConfigError(f"{name} must have shape {shape}, got {arr.shape}")
    if not arr.flags.c_contiguous:
        arr = np.ascontiguousarray(arr)
    return arr
