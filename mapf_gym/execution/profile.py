"""Execution profiles: how ideally the one executor and controller execute an ADG.

A :class:`Profile` is a set of options of :class:`~mapf_gym.execution.ADGExecutor` and
:class:`~mapf_gym.sim.MotionController`, not a second executor. Two are named
(:data:`PROFILES`):

* ``ideal`` (the default): every robot learns of a release at once, drives through every
  released move without stopping, confirms a move as soon as it passes its end, and turns
  with the deadbeat, never-overshooting heading loop.
* ``testbed``: the behaviour of the public testbed SMART (its foot-bot controller and ADG
  server on ARGoS3): a robot fetches released actions only every 10 control steps (1 s at
  10 Hz) and knows nothing beyond what it fetched, so it brakes towards the end of what it
  has; the last move of a drive is confirmed only at rest (within 0.02 m and below a tenth
  of the top speed: 0.05 m/s for the stated robot, 0.2 m/s for SMART's), and a robot that
  knows of nothing after it stops there until it fetches more; consecutive turns
  are one turn (SMART turns by 180 degrees at once); turns follow SMART's PD heading loop
  (:data:`~mapf_gym.sim.control_law.TESTBED_LAW`), which ends within 0.1 degree and turns
  at ``0.144 / 0.14`` times the rate limit (SMART converts the limit to wheel speeds with
  a 0.144 m wheel base; the foot-bot's is 0.14 m). SMART's controller, not its physics,
  limits accelerations: the foot-bot's motors (15 N on 1.6 kg) stop it for a turn at once
  and start its next drive at the speed its controller remembers.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from mapf_gym.errors import ConfigError
from mapf_gym.numbers import check_int, is_finite_number
from mapf_gym.robot import RobotModel
from mapf_gym.sim.control_law import IDEAL_LAW, TESTBED_LAW, ControlLaw

_OPTIONAL = ("confirm_tolerance", "confirm_speed_ratio", "turn_tolerance", "actuator_acceleration")


@dataclass(frozen=True)
class Profile:
    """Options of the executor and its controller (see the module docstring).

    Attributes:
        name: a label reported with results (``ideal``, ``testbed`` or one's own).
        release_poll_steps: 0: a robot learns of a release the moment it is made. ``n >=
            1``: a robot knows nothing at the start, fetches the actions released to it at
            the end of its first control step and then every ``n`` steps, and knows only
            what it fetched (SMART: 10).
        confirm_at_rest: the last move a robot has fetched for a drive is confirmed only
            once the robot rests on its end (``confirm_tolerance``, ``confirm_speed_ratio``)
            instead of when it passes it; a robot that then knows of no next action holds
            there (SMART's robot, with nothing queued, stops its wheels).
        confirm_tolerance: metres from a target within which a robot is on it (``None``:
            the robot's ``position_tolerance``).
        confirm_speed_ratio: a robot is at rest below this fraction of its ``max_speed``,
            i.e. in m/s ``ratio * max_speed`` (``None``: the robot's ``rest_speed``).
        turn_tolerance: heading error, radians, within which a turn is done (``None``: the
            robot's ``heading_tolerance``).
        turn_rate_scale: the turn-rate limit robots actually turn at, as a multiple of the
            robot's ``max_angular_speed`` (1: the limit itself).
        merge_turns: consecutive fetched turns are one turn to the last one's heading.
        actuator_acceleration: the largest speed change the world allows, m/s^2, both ways
            (``None``: the robot's acceleration limits). With a control law that limits
            accelerations itself (``speed_pd``), the world's limit is the motors'.
        control: the controller's :class:`~mapf_gym.sim.control_law.ControlLaw`.

    Raises:
        ConfigError: naming the option at fault.
    """

    name: str = "ideal"
    release_poll_steps: int = 0
    confirm_at_rest: bool = False
    confirm_tolerance: float | None = None
    confirm_speed_ratio: float | None = None
    turn_tolerance: float | None = None
    turn_rate_scale: float = 1.0
    merge_turns: bool = False
    actuator_acceleration: float | None = None
    control: ControlLaw = IDEAL_LAW

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"Profile.name must be a non-empty string, got {self.name!r}")
        steps = self.release_poll_steps
        check_int("Profile.release_poll_steps", steps)
        for flag in ("confirm_at_rest", "merge_turns"):
            if not isinstance(getattr(self, flag), bool):
                raise ConfigError(f"Profile.{flag} must be True or False")
        for key in (*_OPTIONAL, "turn_rate_scale"):
            value = getattr(self, key)
            if value is None and key != "turn_rate_scale":
                continue
            if not (is_finite_number(value) and value > 0):
                raise ConfigError(f"Profile.{key} must be a positive finite number, got {value!r}")
        if not isinstance(self.control, ControlLaw):
            raise ConfigError(f"Profile.control must be a ControlLaw, got {self.control!r}")

    @classmethod
    def named(cls, name: str | Profile) -> Profile:
        """The profile called ``name`` (:data:`PROFILES`); a :class:`Profile` is returned as is.

        Raises:
            ConfigError: for an unknown name, listing the known ones.
        """
        if isinstance(name, Profile):
            return name
        if name not in PROFILES:
            known = ", ".join(PROFILES)
            raise ConfigError(f"unknown execution profile {name!r}; known profiles: {known}")
        return PROFILES[name]

    def effective_robot(self, robot: RobotModel) -> RobotModel:
        """The robot as this profile drives it: tolerances, rest speed and turn-rate limit.

        ``ideal`` returns ``robot`` itself.
        """
        changes: dict[str, float] = {}
        if self.confirm_tolerance is not None:
            changes["position_tolerance"] = self.confirm_tolerance
        if self.confirm_speed_ratio is not None:
            changes["rest_speed"] = self.confirm_speed_ratio * robot.max_speed
        if self.turn_tolerance is not None:
            changes["heading_tolerance"] = self.turn_tolerance
        if self.turn_rate_scale != 1.0:
            changes["max_angular_speed"] = robot.max_angular_speed * self.turn_rate_scale
        return robot.replace(**changes) if changes else robot

    def world_robot(self, robot: RobotModel) -> RobotModel:
        """The robot the world simulates: :meth:`effective_robot` with the actuators' limits."""
        robot = self.effective_robot(robot)
        a = self.actuator_acceleration
        return robot if a is None else robot.replace(max_acceleration=a, max_deceleration=a)

    def to_dict(self) -> dict[str, Any]:
        """All options as a dict (JSON-ready; ``control`` as a nested dict)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "control"}
        out["control"] = asdict(self.control)
        return out


#: Today's behaviour (the default).
IDEAL = Profile()
#: SMART's behaviour (see the module docstring).
TESTBED = Profile(
    name="testbed",
    release_poll_steps=10,
    confirm_at_rest=True,
    confirm_tolerance=0.02,
    confirm_speed_ratio=0.1,
    turn_tolerance=math.radians(0.1),
    turn_rate_scale=0.144 / 0.14,
    merge_turns=True,
    actuator_acceleration=15.0 / 1.6,
    control=TESTBED_LAW,
)
#: The named profiles.
PROFILES: dict[str, Profile] = {"ideal": IDEAL, "testbed": TESTBED}
