"""Set-up helpers of :class:`~mapf_gym.execution.ADGExecutor`: its world, codes and limits."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.execution import kernels as K
from mapf_gym.execution.profile import IDEAL, Profile
from mapf_gym.execution.segments import MOVE, TURN

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.execution.protocol import PhysicsWorld
    from mapf_gym.robot import RobotModel
    from mapf_gym.sim.uncertainty import Uncertainty


def controller_modes() -> tuple[int, int, int]:
    """The HOLD, TURN and DRIVE codes of :class:`~mapf_gym.sim.modes.ControlMode`, as ints."""
    from mapf_gym.sim.modes import ControlMode

    return int(ControlMode.HOLD), int(ControlMode.TURN), int(ControlMode.DRIVE)


def check_options(
    stall_time: float,
    stall_distance: float,
    overshoot_tolerance: float,
    record_rate: float | None,
    max_time: float | None,
) -> None:
    """Check the executor's numeric options (seconds, metres, samples per second).

    Raises:
        ConfigError: naming the first option out of range.
    """
    if not stall_time > 0 or not stall_distance > 0:
        raise ConfigError(
            f"stall_time and stall_distance must be positive, got {stall_time}, {stall_distance}"
        )
    if not overshoot_tolerance >= 0:
        raise ConfigError(f"overshoot_tolerance must be >= 0, got {overshoot_tolerance}")
    if record_rate is not None and not record_rate > 0:
        raise ConfigError(f"record_rate must be positive, got {record_rate}")
    if max_time is not None and not max_time > 0:
        raise ConfigError(f"max_time must be positive, got {max_time}")


def world_for(world: PhysicsWorld, uncertainty: Uncertainty | None) -> PhysicsWorld:
    """The world to run in: ``world``, or a new World like it carrying ``uncertainty``.

    The world passed in is never changed: a model given for a world without one goes to a
    new :class:`~mapf_gym.sim.World` with the same grid, robot and separation horizon.

    Raises:
        ConfigError: if the world has another model, or is not a World and has none.
    """
    if uncertainty is None or world.owns_model(uncertainty):
        return world
    if world.uncertainty is not None:
        raise ConfigError("the world already has another uncertainty model")
    from mapf_gym.sim import World

    if type(world) is not World:
        raise ConfigError(
            f"give the uncertainty model to the {type(world).__name__} itself: the executor "
            "can only build a like World for a mapf_gym.sim.World"
        )
    grid, horizon = world.grid, world.separation_horizon
    return World(grid, world.robot, uncertainty=uncertainty, separation_horizon=horizon)


def kernel_params(
    robot: RobotModel,
    stall_distance: float,
    overshoot_tolerance: float,
    profile: Profile = IDEAL,
) -> np.ndarray:
    """The parameter vector of :mod:`mapf_gym.execution.kernels` (indexed by ``K.P_*``).

    Tolerances and the rest speed are the robot's as the profile drives it
    (:meth:`~mapf_gym.execution.profile.Profile.effective_robot`).
    """
    robot = profile.effective_robot(robot)
    p = np.zeros(K.NUM_PARAMS)
    p[K.P_TOL] = robot.position_tolerance
    p[K.P_REST] = robot.rest_speed
    p[K.P_HTOL] = robot.heading_tolerance
    p[K.P_ALPHA] = robot.max_angular_acceleration
    p[K.P_HOLD], p[K.P_TURN], p[K.P_DRIVE] = controller_modes()
    p[K.P_STALL_D] = stall_distance
    p[K.P_OVER] = overshoot_tolerance
    p[K.P_CONFIRM] = float(profile.confirm_at_rest)
    p[K.P_MERGE] = float(profile.merge_turns)
    return p


def default_max_time(
    robot: RobotModel,
    kind: np.ndarray,
    start_pos: np.ndarray,
    end_pos: np.ndarray,
    robot_of: np.ndarray,
    num_robots: int,
) -> float:
    """A generous time limit, s: 20 times the longest solo rest-to-rest run, plus 10 min.

    Args:
        robot: the robot model (turn and straight-move times).
        kind: ``[A]`` action kinds (``MOVE`` / ``TURN``).
        start_pos: ``[A, 2]`` action start points, metres.
        end_pos: ``[A, 2]`` action end points, metres.
        robot_of: ``[A]`` the robot of each action.
        num_robots: number of robots.
    """
    cost = np.where(kind == TURN, robot.quarter_turns_time(1), 0.0)
    moves = np.flatnonzero(kind == MOVE)
    if len(moves):
        dist = np.round(np.linalg.norm(end_pos[moves] - start_pos[moves], axis=1), 9)
        lengths, inverse = np.unique(dist, return_inverse=True)
        times = np.array([robot.straight_time(d) for d in lengths.tolist()])
        cost[moves] = times[inverse.reshape(-1)]
    per_robot = np.bincount(robot_of, weights=cost, minlength=num_robots)
    longest = float(per_robot.max()) if len(per_robot) else 0.0
    return 600.0 + 20.0 * longest
