"""Tests of the World's command arrays (limits row, input checks)."""

import math

import numpy as np
import pytest

from mapf_gym.errors import ExecutionError
from mapf_gym.robot import RobotModel
from mapf_gym.sim.commands import checked_commands, command_limits, disturbance_offsets


def test_limits_follow_the_robot_model():
    r = RobotModel()
    lim = command_limits(r)
    assert lim[0] == r.control_dt and lim[1] == r.max_speed
    assert lim[2] == pytest.approx(r.max_acceleration * r.control_dt)
    assert lim[4] == r.max_angular_speed


def test_unlimited_angular_acceleration_is_a_finite_sentinel():
    lim = command_limits(RobotModel(max_angular_acceleration=math.inf))
    assert lim[5] == 1e300


def test_shapes_are_checked():
    v, w, c = checked_commands(2, [0.1, 0.2], [0.0, 0.0], None)
    assert v.dtype == np.float64 and c.shape == (0,)
    with pytest.raises(ExecutionError, match=r"shape \(2,\)"):
        checked_commands(2, [0.1], [0.0, 0.0], None)
    with pytest.raises(ExecutionError, match="disturbance"):
        disturbance_offsets((np.zeros((3, 2)), np.zeros(2)), 2)
