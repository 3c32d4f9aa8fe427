"""How :class:`~mapf_gym.sim.MotionController` turns errors into commands: :class:`ControlLaw`.

The robot (:class:`~mapf_gym.robot.RobotModel`) gives the limits and the default gains; a
control law chooses the shape of the loops. :data:`IDEAL_LAW` (the default) is the package's
own controller: deadbeat, never overshooting. :data:`TESTBED_LAW` is the controller of the
public testbed SMART (``client/controllers/footbot_diffusion``), whose in-place turns have a
slow tail:

* Turns by a PD loop on the heading error: 0.008 m/s of wheel speed per degree of error plus
  0.001 m/s per degree/s of its rate of change, on the foot-bot's 0.14 m wheel base, i.e.
  ``kp = 0.016 / 0.14 * 180 / pi = 6.548`` (rad/s) per rad and ``kd = 0.002 / 0.14 * 180 /
  pi = 0.8185`` (rad/s) per (rad/s), clamped at the turn-rate limit and free to overshoot.
* The simulator under it (ARGoS's ``dynamics2d``, a chipmunk space stepped 10 times per
  control step) moves each robot during the first of those 10 physics steps with its previous
  velocity, so the turn rate a robot executes is ``0.9`` of its new command plus ``0.1`` of
  its previous one (``turn_rate_lag = 0.1``). That lag is what makes its PD loop settle.
* Reference speed ``min(v_max, 0.9 sqrt(2 b d))`` for a remaining distance ``d`` (``b`` the
  deceleration limit), tracked by a PD loop on the speed error: each step the speed command
  changes by the error plus its change since the last step (``speed_kp = 10`` /s,
  ``speed_kd = 1`` at 10 Hz), by at most the acceleration limit times the step. The loop
  starts from its own last drive command, which it keeps through turns (which command no
  forward speed): a drive after a turn starts at the speed the last one was confirmed at.

Everything not listed keeps the ideal law (drive-heading PID, cross-track correction,
alignment before driving).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from mapf_gym.errors import ConfigError
from mapf_gym.numbers import check_non_negative

_SMART_WHEEL_BASE = 0.14  # m, the ARGoS foot-bot's distance between its wheels
_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class ControlLaw:
    """Options of the motion controller's loops (the robot gives limits and default gains).

    Attributes:
        turn_kp: heading gain in TURN mode, (rad/s) per rad (``None``: the robot's
            ``heading_kp``).
        turn_ki: heading integral gain in TURN mode, (rad/s) per (rad s) (``None``: the
            robot's ``heading_ki``).
        turn_kd: heading derivative gain in TURN mode, (rad/s) per (rad/s), on the change of
            the error since the last step (``None``: the robot's ``heading_kd``).
        turn_guard: keep every step of a turn from crossing the target heading (and within
            the rate from which the robot can still stop on it); ``False``: the turn
            command is only clamped at the turn-rate limit, and may overshoot.
        turn_rate_lag: in ``[0, 1)``, the share of the previous step's turn-rate command in
            the turn rate a robot executes (an actuator lag; 0: none).
        stop_margin: 0 for the exact discrete-time stopping curve capped by the robot's
            ``position_kp`` (robots arrive as fast as they can); a number in ``(0, 1]`` for
            the reference speed ``min(v_max, stop_margin * sqrt(2 b d))``.
        speed_pd: ``False``: the speed reference is a hard ceiling, approached from below
            by the speed PID; ``True``: SMART's speed loop: in DRIVE the speed PID alone
            tracks the reference (the speed may lag above it while braking), changing the
            controller's own last drive command by at most the acceleration (deceleration)
            limit times the step, and TURN and HOLD command no forward speed (the robot
            stops as fast as the world lets it) while that command is kept.
        speed_kp: speed gain, (m/s^2) per (m/s) (``None``: the robot's ``speed_kp``).
        speed_kd: speed derivative gain, (m/s^2) per (m/s^2) (``None``: the robot's).

    Raises:
        ConfigError: naming the option at fault.
    """

    turn_kp: float | None = None
    turn_ki: float | None = None
    turn_kd: float | None = None
    turn_guard: bool = True
    turn_rate_lag: float = 0.0
    stop_margin: float = 0.0
    speed_pd: bool = False
    speed_kp: float | None = None
    speed_kd: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("turn_guard", "speed_pd"):
                if not isinstance(value, bool):
                    raise ConfigError(f"ControlLaw.{f.name} must be True or False, got {value!r}")
                continue
            if value is None and f.name not in ("turn_rate_lag", "stop_margin"):
                continue
            check_non_negative(f"ControlLaw.{f.name}", value)
        if not self.turn_rate_lag < 1:
            raise ConfigError(f"ControlLaw.turn_rate_lag must be < 1, got {self.turn_rate_lag!r}")
        if not self.stop_margin <= 1:
            raise ConfigError(f"ControlLaw.stop_margin must be <= 1, got {self.stop_margin!r}")

    def gains(self, robot: object) -> tuple[float, ...]:
        """``(turn_kp, turn_ki, turn_kd, speed_kp, speed_kd)`` with ``None`` -> the robot's."""

        def pick(own: float | None, name: str) -> float:
            return float(getattr(robot, name) if own is None else own)

        return (
            pick(self.turn_kp, "heading_kp"),
            pick(self.turn_ki, "heading_ki"),
            pick(self.turn_kd, "heading_kd"),
            pick(self.speed_kp, "speed_kp"),
            pick(self.speed_kd, "speed_kd"),
        )


#: The package's own controller (deadbeat, never overshooting): today's behaviour.
IDEAL_LAW = ControlLaw()
#: SMART's foot-bot controller on ARGoS (see the module docstring).
TESTBED_LAW = ControlLaw(
    turn_kp=2 * 0.008 / _SMART_WHEEL_BASE * _DEG,
    turn_ki=0.0,
    turn_kd=2 * 0.001 / _SMART_WHEEL_BASE * _DEG,
    turn_guard=False,
    turn_rate_lag=0.1,
    stop_margin=0.9,
    speed_pd=True,
    speed_kp=10.0,
    speed_kd=1.0,
)
