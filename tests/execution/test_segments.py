import numpy as np
import pytest

from mapf_gym.errors import ExecutionError
from mapf_gym.execution.segments import (
    MOVE,
    TURN,
    check_actions,
    count_passed,
    heading_before,
    remaining_along,
    segment_ends,
    straight_runs,
)


def test_straight_runs_split_on_turn_heading_and_robot():
    kind = np.array([MOVE, MOVE, TURN, MOVE, MOVE, MOVE, MOVE, TURN, TURN])
    heading = np.array([1, 1, 2, 2, 2, 3, 3, 0, 1])
    robot = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1])
    assert straight_runs(kind, heading, robot).tolist() == [1, 1, 2, 4, 4, 5, 6, 7, 8]


def test_straight_runs_empty():
    assert straight_runs(np.zeros(0), np.zeros(0), np.zeros(0)).shape == (0,)


def test_segment_ends_stop_at_release_or_run_end():
    run_end = np.array([3, 3, 3, 3, 4, 7, 7, 7])
    cur = np.array([0, 0, 5, 4, 6])
    rel = np.array([8, 2, 6, 4, 8])
    # robot 0: whole run; 1: released up to 1; 2: only action 5; 3: nothing released; 4: run end
    assert segment_ends(cur, rel, run_end).tolist() == [3, 1, 5, -1, 7]


def test_remaining_along_is_signed_projection():
    pos = np.array([[0.5, 0.5], [3.0, 0.7], [1.0, 2.0]])
    tgt = np.array([[2.5, 0.5], [2.5, 0.5], [1.0, 1.5]])
    dirs = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_allclose(remaining_along(pos, tgt, dirs), [2.0, -0.5, 0.5])


def test_count_passed_counts_consecutive_ends_within_tolerance():
    end_pos = np.array([[1.0, 0.5], [1.5, 0.5], [2.0, 0.5], [2.5, 0.5], [0.5, 1.0], [0.5, 1.5]])
    pos = np.array([[1.49, 0.52], [0.9, 0.5], [3.0, 0.5], [0.5, 1.2]])
    cur = np.array([0, 0, 1, 4])
    seg_end = np.array([3, 3, 2, 5])
    dirs = np.array([[1.0, 0.0], [1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    k = count_passed(pos, cur, seg_end, end_pos, dirs, 0.02)
    # 1.49 is within 2 cm of 1.5 -> two passed; 0.9 none; 3.0 passes 1 and 2 but the
    # segment ends at 2; 1.2 passes the end at y = 1.0 only.
    assert k.tolist() == [2, 0, 2, 1]


def test_heading_before_uses_start_heading_for_first_actions():
    heading = np.array([1, 1, 2, 3])
    offsets = np.array([0, 3, 3, 4])
    assert heading_before(heading, offsets, np.array([0, 2, 3])).tolist() == [0, 1, 1, 3]


def _one_robot(kind, heading, qt, start, end, h0=1):
    check_actions(np.array(kind), np.array(heading), np.array(qt), np.array(start, float),
                  np.array(end, float), np.array([0, len(kind)]), np.array([h0]))


def test_check_actions_accepts_turn_then_drive():
    _one_robot([TURN, MOVE, MOVE], [2, 2, 2], [1, 0, 0],
               [[0.5, 0.5], [0.5, 0.5], [0.5, 1.0]], [[0.5, 0.5], [0.5, 1.0], [0.5, 1.5]])


def test_check_actions_rejects_sideways_move():
    with pytest.raises(ExecutionError, match="robot 0, action 0"):
        _one_robot([MOVE], [2], [0], [[0.5, 0.5]], [[0.5, 1.0]], h0=1)


def test_check_actions_rejects_backwards_move_and_wrong_turn():
    with pytest.raises(ExecutionError, match="move"):
        _one_robot([MOVE], [1], [0], [[1.5, 0.5]], [[1.0, 0.5]])
    with pytest.raises(ExecutionError, match="turn"):
        _one_robot([TURN], [3], [1], [[0.5, 0.5]], [[0.5, 0.5]], h0=1)
