from types import SimpleNamespace

import numpy as np

from mapf_gym.execution.stall import _find_cycle, describe_stall


def test_find_cycle_in_wait_graph():
    graph = {0: [(1, 4)], 1: [(2, 0)], 2: [(0, 7)], 3: [(0, 1)]}
    cycle = _find_cycle(graph)
    assert sorted(cycle) == [0, 1, 2]
    assert _find_cycle({0: [(1, 0)], 1: [(2, 3)]}) == []


def _fake(waits, finished, current, num_actions):
    return SimpleNamespace(
        finished=np.array(finished),
        current=np.array(current),
        num_actions=np.array(num_actions),
        num_robots=len(finished),
        stall_time=60.0,
        max_time=100.0,
        time=61.0,
        targets=np.zeros((len(finished), 2)),
        waiting_on=lambda r: waits.get(r, []),
    )


def test_describe_stall_reports_a_deadlock_cycle():
    ex = _fake({0: [(1, 2)], 1: [(0, 5)]}, [False, False, True], [3, 2, 4], [9, 9, 4])
    robots, msg = describe_stall(ex, "stalled")
    assert sorted(robots) == [0, 1]
    assert "deadlock" in msg and "robot 0 (action 3) waits for robot 1 action 2" in msg
    assert "2 of 3 robots unfinished" in msg


def test_describe_stall_names_stuck_robot_and_timeout():
    ex = _fake({1: [(0, 2)]}, [False, False], [3, 0], [3, 5])
    robots, msg = describe_stall(ex, "timeout")
    assert robots == (0,) and "time limit of 100 s" in msg
    assert "robot 0 has done its actions but is not at rest on its goal" in msg
