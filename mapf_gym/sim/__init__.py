"""Physics simulation: the pymunk world, motion control, uncertainty and trajectories.

Typical loop (one control step of ``robot.control_dt`` seconds)::

    world = World(grid, robot)
    world.reset(positions, angles)
    ctrl = MotionController(robot, world.num_robots)
    v, w = ctrl.command(world.positions, world.angles, world.speeds, mode, target, angle)
    world.step(v, w)
"""

from mapf_gym.sim.control import DRIVE, HOLD, TURN, MotionController
from mapf_gym.sim.trajectory import Trajectory
from mapf_gym.sim.uncertainty import (
    ActuationDisturbance,
    CommunicationLatency,
    Composite,
    RandomDelay,
    SpeedNoise,
    Uncertainty,
)
from mapf_gym.sim.world import World

__all__ = [
    "DRIVE",
    "HOLD",
    "TURN",
    "ActuationDisturbance",
    "CommunicationLatency",
    "Composite",
    "MotionController",
    "RandomDelay",
    "SpeedNoise",
    "Trajectory",
    "Uncertainty",
    "World",
]
