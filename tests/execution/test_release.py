import numpy as np

from mapf_gym.execution.release import ReleaseState


def _state():
    # robot 0: actions 0..3, robot 1: 4..6, robot 2: 7
    # edges: 5 -> 1 (robot 0's action 1 waits for robot 1's action 1), 0 -> 4, 2 -> 7, 6 -> 7
    return ReleaseState(np.array([0, 4, 7, 8]), np.array([5, 0, 2, 6]), np.array([1, 4, 7, 7]))


def test_initial_release_stops_at_first_blocked_action():
    s = _state()
    assert s.released_end.tolist() == [1, 4, 7]


def test_deliver_releases_in_order_and_reports_robots():
    s = _state()
    assert s.deliver(np.array([0])).tolist() == [1]
    assert s.released_end.tolist() == [1, 7, 7]
    assert s.deliver(np.array([4, 5])).tolist() == [0]
    assert s.released_end.tolist() == [4, 7, 7]
    assert s.deliver(np.array([2])).tolist() == []  # robot 2 still waits for action 6
    assert s.waiting_on(7) == [6]
    assert s.deliver(np.array([6])).tolist() == [2]
    assert s.released_end.tolist() == [4, 7, 8]


def test_long_free_runs_advance_past_the_window():
    n = 100
    s = ReleaseState(np.array([0, n, n + 1]), np.array([n]), np.array([n - 1]))
    assert s.released_end.tolist() == [n - 1, n + 1]
    s.deliver(np.array([n]))
    assert s.released_end.tolist() == [n, n + 1]


def test_reset_forgets_deliveries():
    s = _state()
    s.deliver(np.array([0, 5]))
    s.reset()
    assert s.released_end.tolist() == [1, 4, 7]
    assert not s.delivered.any()
