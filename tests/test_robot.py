import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from mapf_gym.errors import ConfigError
from mapf_gym.robot import RobotModel


def test_default_timings_match_the_brief():
    r = RobotModel()
    assert r.diameter == pytest.approx(0.35)
    for d in (0.625, 1.0, 2.0, 3.0, 10.0):
        assert r.straight_time(d) == pytest.approx(2 * d + 1.25)
    assert r.quarter_turns_time(1) == pytest.approx(3.0)
    assert r.quarter_turns_time(2) == pytest.approx(6.0)
    assert r.move_time(3) == pytest.approx(7.25)


def test_short_moves_are_triangular():
    r = RobotModel()
    # below the ramp distance the robot never reaches top speed: t = 2 sqrt(d / a)
    assert r.straight_time(0.5) == pytest.approx(2 * math.sqrt(0.5 / 0.4))
    assert r.straight_time(0.0) == 0.0


def test_changing_a_parameter_changes_timings():
    fast = RobotModel(max_speed=1.0, max_acceleration=1.0, max_deceleration=1.0)
    assert fast.straight_time(3.0) == pytest.approx(3.0 + 1.0)
    slow_turn = RobotModel(max_angular_speed=math.radians(90))
    assert slow_turn.quarter_turns_time(1) == pytest.approx(1.0)
    ramped = RobotModel(max_angular_acceleration=math.radians(30))
    # ramp to 30 deg/s takes 1 s; 90 deg = 3 s cruise-equivalent + 1 s of ramps
    assert ramped.quarter_turns_time(1) == pytest.approx(4.0)


@given(st.floats(0.01, 20.0), st.floats(0.0, 1.0))
def test_profile_inverse_and_monotone(distance, fraction):
    r = RobotModel(max_deceleration=0.3)
    s = fraction * distance
    t = r.straight_time_at(s, distance)
    assert 0.0 <= t <= r.straight_time(distance) + 1e-9
    assert r.straight_distance_at(t, distance) == pytest.approx(s, abs=1e-6)
    assert r.straight_distance_at(r.straight_time(distance), distance) == pytest.approx(distance)


@pytest.mark.parametrize(
    "change",
    [
        {"radius": -0.1},
        {"max_speed": 0.0},
        {"control_rate": float("nan")},
        {"radius": 0.6},
        {"physics_substeps": 0},
        {"heading_kp": -1.0},
        {"max_acceleration": "fast"},
        {"control_rate": math.inf},
        {"control_rate": 1000.5},
        {"max_speed": math.inf},
        {"radius": math.inf},
        {"mass": math.inf},
        {"cell_size": math.inf},
        {"position_tolerance": math.inf},
        {"rest_speed": -math.inf},
        {"max_deceleration": float("nan")},
        {"heading_kp": math.inf},
        {"lateral_kp": math.inf},
        {"lateral_kp": -0.5},
        {"position_kp": float("nan")},
        {"physics_substeps": 101},
        {"physics_substeps": 2.0},
        {"physics_substeps": True},
        {"mass": True},
        {"max_angular_acceleration": 0.0},
        {"max_angular_acceleration": float("nan")},
    ],
)
def test_bad_parameters_are_rejected(change):
    with pytest.raises(ConfigError, match="RobotModel|diameter"):
        RobotModel(**change)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"control_rate": math.inf}, "control_rate must be finite"),
        ({"control_rate": 5000.0}, r"control_rate must be in \(0, 1000\] Hz"),
        ({"physics_substeps": 500}, r"physics_substeps must be an integer in \[1, 100\]"),
        ({"max_speed": math.inf}, "max_speed must be finite"),
    ],
)
def test_bad_parameter_messages_name_the_parameter_and_bound(change, words):
    with pytest.raises(ConfigError, match=words):
        RobotModel(**change)


def test_bounds_are_inclusive_and_inf_angular_acceleration_means_no_limit():
    r = RobotModel(control_rate=1000.0, physics_substeps=100, max_angular_acceleration=math.inf)
    assert r.physics_dt == pytest.approx(1e-5)
    assert r.quarter_turns_time(1) == pytest.approx(3.0)
    assert RobotModel(heading_ki=0.0, lateral_kp=0.0).lateral_kp == 0.0


def test_replace_and_dict():
    r = RobotModel().replace(max_speed=0.8)
    assert r.max_speed == 0.8
    assert r.to_dict()["max_speed"] == 0.8
    assert r.control_dt == pytest.approx(0.1)
    assert RobotModel(physics_substeps=4).physics_dt == pytest.approx(0.025)
    with pytest.raises(ConfigError):
        r.replace(max_speed=-1.0)
    with pytest.raises(ConfigError):
        r.straight_time(-1.0)
