import numpy as np
import pytest

from mapf_gym.errors import ExecutionError
from mapf_gym.execution.kernels import replan_robot
from mapf_gym.execution.segments import (
    MOVE,
    TURN,
    advance_passed,
    check_actions,
    heading_before,
    straight_runs,
)


def test_straight_runs_split_on_turn_heading_and_robot():
    kind = np.array([MOVE, MOVE, TURN, MOVE, MOVE, MOVE, MOVE, TURN, TURN])
    heading = np.array([1, 1, 2, 2, 2, 3, 3, 0, 1])
    robot = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1])
    assert straight_runs(kind, heading, robot).tolist() == [1, 1, 2, 4, 4, 5, 6, 7, 8]


def test_straight_runs_empty():
    assert straight_runs(np.zeros(0), np.zeros(0), np.zeros(0)).shape == (0,)


def test_advance_passed_counts_consecutive_ends_within_tolerance():
    end_pos = np.array([[1.0, 0.5], [1.5, 0.5], [2.0, 0.5], [2.5, 0.5], [0.5, 1.0], [0.5, 1.5]])
    # 1.49 is within 2 cm of 1.5: two passed (lateral offset ignored)
    assert advance_passed(1.49, 0.52, 0, 3, end_pos, 1.0, 0.0, 0.02) == 2
    assert advance_passed(0.9, 0.5, 0, 3, end_pos, 1.0, 0.0, 0.02) == 0
    # beyond the whole segment: stops at the segment's end
    assert advance_passed(3.0, 0.5, 1, 2, end_pos, 1.0, 0.0, 0.02) == 3
    # driving south (+y): passes y = 1.0 only
    assert advance_passed(0.5, 1.2, 4, 5, end_pos, 0.0, 1.0, 0.02) == 5


def _replan(cur, released_end, mode, pos=(0.5, 0.5), speed=0.0, tpos=(0.5, 0.5)):
    # robot 0's actions: 0 turn to east, 1-4 four half moves east, 5 turn south, 6 half move
    kind = np.array([TURN, MOVE, MOVE, MOVE, MOVE, TURN, MOVE])
    heading = np.array([1, 1, 1, 1, 1, 2, 2])
    end_pos = np.array(
        [[0.5, 0.5], [1.0, 0.5], [1.5, 0.5], [2.0, 0.5], [2.5, 0.5], [2.5, 0.5], [2.5, 1.0]]
    )
    run_end = straight_runs(kind, heading, np.zeros(7, dtype=np.int64))
    st = dict(
        cur=np.array([cur]),
        seg_end=np.array([-1]),
        dirs=np.zeros((1, 2)),
        mode=np.array([mode], dtype=np.int8),
        tpos=np.array([tpos], float),
        tang=np.zeros(1),
        settle=np.zeros(1, bool),
        finished=np.zeros(1, bool),
    )
    params = np.array([0.02, 0.01, 0.0175, np.inf, 0, 1, 2, 0.05])
    replan_robot(
        0,
        np.array([pos], float),
        np.array([speed]),
        st["cur"],
        st["seg_end"],
        st["dirs"],
        st["mode"],
        st["tpos"],
        st["tang"],
        st["settle"],
        st["finished"],
        kind,
        heading,
        end_pos,
        run_end,
        np.array([[2.5, 1.0]]),
        np.array([True]),
        np.array([7]),
        np.array([released_end]),
        params,
    )
    return st


def test_replan_drives_through_every_released_straight_move():
    st = _replan(cur=1, released_end=7, mode=0)
    assert st["mode"][0] == 2 and st["seg_end"][0] == 4
    np.testing.assert_allclose(st["tpos"][0], [2.5, 0.5])
    np.testing.assert_allclose(st["dirs"][0], [1.0, 0.0])


def test_replan_stops_at_the_end_of_what_is_released():
    st = _replan(cur=1, released_end=3, mode=2)
    assert st["seg_end"][0] == 2
    np.testing.assert_allclose(st["tpos"][0], [1.5, 0.5])


def test_replan_waits_and_settles_before_turning():
    waiting = _replan(cur=1, released_end=1, mode=1)
    assert waiting["mode"][0] == 0 and waiting["seg_end"][0] == -1
    moving = _replan(cur=5, released_end=7, mode=2, pos=(2.45, 0.5), speed=0.1, tpos=(2.5, 0.5))
    assert moving["settle"][0] and moving["mode"][0] == 2
    resting = _replan(cur=5, released_end=7, mode=2, pos=(2.49, 0.5), speed=0.0, tpos=(2.5, 0.5))
    assert resting["mode"][0] == 1 and resting["tang"][0] == pytest.approx(np.pi / 2)


def test_replan_after_last_action_drives_onto_goal():
    st = _replan(cur=7, released_end=7, mode=2)
    assert st["mode"][0] == 2
    np.testing.assert_allclose(st["tpos"][0], [2.5, 1.0])


def test_heading_before_uses_start_heading_for_first_actions():
    heading = np.array([1, 1, 2, 3])
    offsets = np.array([0, 3, 3, 4])
    assert heading_before(heading, offsets, np.array([0, 2, 3])).tolist() == [0, 1, 1, 3]


def _one_robot(kind, heading, qt, start, end, h0=1):
    check_actions(
        np.array(kind),
        np.array(heading),
        np.array(qt),
        np.array(start, float),
        np.array(end, float),
        np.array([0, len(kind)]),
        np.array([h0]),
    )


def test_check_actions_accepts_turn_then_drive():
    _one_robot(
        [TURN, MOVE, MOVE],
        [2, 2, 2],
        [1, 0, 0],
        [[0.5, 0.5], [0.5, 0.5], [0.5, 1.0]],
        [[0.5, 0.5], [0.5, 1.0], [0.5, 1.5]],
    )


def test_check_actions_rejects_sideways_move():
    with pytest.raises(ExecutionError, match="robot 0, action 0"):
        _one_robot([MOVE], [2], [0], [[0.5, 0.5]], [[0.5, 1.0]], h0=1)


def test_check_actions_rejects_backwards_move_and_wrong_turn():
    with pytest.raises(ExecutionError, match="move"):
        _one_robot([MOVE], [1], [0], [[1.5, 0.5]], [[1.0, 0.5]])
    with pytest.raises(ExecutionError, match="turn"):
        _one_robot([TURN], [3], [1], [[0.5, 0.5]], [[0.5, 0.5]], h0=1)
