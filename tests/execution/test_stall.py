from types import SimpleNamespace

import numpy as np

from mapf_gym.execution.stall import StallClock, _find_cycle, describe_stall, stall_clock_rate


def test_find_cycle_in_wait_graph():
    graph = {0: [(1, 4)], 1: [(2, 0)], 2: [(0, 7)], 3: [(0, 1)]}
    cycle = _find_cycle(graph)
    assert sorted(cycle) == [0, 1, 2]
    assert _find_cycle({0: [(1, 0)], 1: [(2, 3)]}) == []


def _fake(waits, finished, current, num_actions, held=None, idle_held=False):
    return SimpleNamespace(
        policy_held=np.zeros(len(finished), bool) if held is None else np.array(held),
        idle_held=idle_held,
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


def test_describe_stall_names_held_robots_without_blame():
    ex = _fake({2: [(0, 1)]}, [False, False, False], [1, 2, 0], [4, 4, 3], held=[1, 0, 0])
    robots, msg = describe_stall(ex, "timeout")
    assert robots == (1,)
    assert "the policy holds robot 0 (in action 1 of 4)" in msg
    assert "robot 1 is stuck in action 2 of 4" in msg and "robot 0 is stuck" not in msg
    assert "1 robot waits for them" in msg
    ex = _fake({1: [(0, 1)]}, [False, False], [1, 0], [4, 3], held=[1, 1], idle_held=True)
    robots, msg = describe_stall(ex, "stalled")
    assert robots == () and "stuck" not in msg and "1 robot waits for it" in msg
    assert "not counting the time the policy held robots back" in msg


def test_stall_clock_rate():
    busy = np.array([True, True, False, True])
    finished = np.array([False, False, False, True])
    none = np.zeros(4, bool)
    assert stall_clock_rate(busy, finished, none, None) == 1.0
    assert stall_clock_rate(busy, finished, np.array([0, 1, 0, 0], bool), None) == 0.0
    # holding a robot without work (waiting, or finished) does not stop the clock
    assert stall_clock_rate(busy, finished, np.array([0, 0, 1, 1], bool), None) == 1.0
    scale = np.array([0.5, 0.8, 0.0, 0.1])  # only busy, unfinished robots count
    assert stall_clock_rate(busy, finished, none, scale) == 0.5
    assert stall_clock_rate(np.zeros(4, bool), finished, none, scale) == 1.0


def test_stall_clock_counts_steps_and_pauses_for_the_policy():
    clock = StallClock(2, stall_steps=3)
    busy, finished = np.array([True, False]), np.zeros(2, bool)
    assert not clock.tick(False) and not clock.tick(False) and clock.tick(False)
    assert not clock.tick(True) and clock.idle == 0.0
    clock.restrain(busy, finished, np.array([True, False]), None)
    for _ in range(10):  # the busy robot 0 is held: the clock stands still
        assert not clock.tick(False)
    assert clock.idle == 0.0 and clock.idle_held and clock.held.tolist() == [True, False]
    clock.restrain(busy, finished, None, np.array([0.5, 0.0]))  # robot 1 not busy
    assert clock.held.tolist() == [False, True]
    assert not clock.tick(False) and clock.idle == 0.5
    clock.restrain(busy, finished, None, None)  # no policy input: full rate, nobody held
    assert clock.held.tolist() == [False, False]
    assert not clock.tick(False) and not clock.tick(False) and clock.tick(False)
    clock.reset()
    assert clock.idle == 0.0 and not clock.idle_held
