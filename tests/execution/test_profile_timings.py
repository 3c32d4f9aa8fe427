"""Execution profiles against SMART's measured timings (testbed) and today's (ideal).

SMART's figures (issue 13): one robot on an empty map, seconds, with the stated robot and
(second column) SMART's shipped one; and two robots whose releases wait on each other
(measured on a SMART build: ``benchmarks/vs_smart.py``'s ARGoS set-up, per-robot finish
times). Robots start facing north, as SMART's do.
"""

import numpy as np
import pytest

from mapf_gym.execution import ADGExecutor, execute, make_executor
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan, RobotPath
from mapf_gym.robot import RobotModel
from mapf_gym.sim.uncertainty import RandomDelay

OPEN = GridMap(np.ones((24, 12), dtype=bool))
S = (5, 22)


def _north(cells):
    return [(5, 22 - k) for k in range(cells + 1)]


CASES = {  # name: (path, SMART stated, SMART testbed, ideal stated, ideal testbed)
    "1 cell": (_north(1), 3.3, 2.7, 3.3, 2.9),
    "2 cells": (_north(2), 5.4, 3.9, 5.3, 4.0),
    "5 cells": (_north(5), 11.5, 6.3, 11.3, 6.4),
    "10 cells": (_north(10), 21.7, 9.1, 21.3, 9.0),
    "20 cells": (_north(20), 42.1, 14.1, 41.3, 14.0),
    "90 turn + 1 cell": ([S, (6, 22)], 7.2, 4.7, 6.3, 3.9),
    "180 turn + 1 cell": ([S, (5, 23)], 10.2, 5.7, 9.3, 4.9),
    "move, 90 turn, move": ([S, (5, 21), (6, 21)], 10.3, 7.0, 9.6, 6.8),
    "wait, 1 cell": ([S, S, (5, 21)], 3.3, 2.7, 3.3, 2.9),
}
ROBOTS = {"stated": RobotModel.stated(), "testbed": RobotModel.testbed()}

TWO_ROBOTS = {  # name: (cell paths, SMART finish times stated, SMART finish times testbed)
    # robot 1 drives to the edge midpoint, stops there and waits for robot 0 to turn and leave
    "wait at an edge midpoint": (
        [[(3, 2), (4, 2)], [(3, 3), (3, 3), (3, 2), (3, 1)]],
        (7.2, 10.3),
        (4.7, 7.1),
    ),
    "follow one cell behind": (
        [[(3, 4), (3, 3), (3, 2), (3, 1)], [(3, 5), (3, 4), (3, 3), (3, 2)]],
        (7.4, 8.3),
        (4.8, 6.2),
    ),
    "turn into a cell just left": (
        [[(3, 2), (4, 2), (5, 2)], [(2, 3), (2, 2), (3, 2), (3, 1)]],
        (9.3, 17.4),
        (5.9, 11.3),
    ),
}


def _aet(path, robot, profile):
    inst = Instance(OPEN, [path[0]], [path[-1]])
    res = execute(Plan.from_cell_paths([path]), inst, robot, profile=profile)
    assert res.status == "completed" and res.profile == getattr(profile, "name", profile)
    return res.aet


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("case", CASES)
def test_testbed_profile_matches_smart(case, robot):
    path, smart_stated, smart_testbed, _, _ = CASES[case]
    smart = smart_stated if robot == "stated" else smart_testbed
    assert abs(_aet(path, ROBOTS[robot], "testbed") - smart) <= 0.2


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("case", CASES)
def test_ideal_profile_keeps_todays_timings(case, robot):
    path, _, _, ideal_stated, ideal_testbed = CASES[case]
    ideal = ideal_stated if robot == "stated" else ideal_testbed
    assert _aet(path, ROBOTS[robot], "ideal") == pytest.approx(ideal, abs=0.051)


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("case", TWO_ROBOTS)
def test_testbed_profile_matches_smart_on_two_robots(case, robot):
    paths, smart_stated, smart_testbed = TWO_ROBOTS[case]
    inst = Instance(OPEN, [p[0] for p in paths], [p[-1] for p in paths])
    res = execute(Plan.from_cell_paths(paths), inst, ROBOTS[robot], profile="testbed")
    smart = smart_stated if robot == "stated" else smart_testbed
    assert res.status == "completed"
    assert res.finish_times == pytest.approx(smart, abs=0.2)


def test_a_robot_with_nothing_more_fetched_stops_where_its_move_was_confirmed():
    # SMART's robot has nothing queued once its last fetched move is confirmed at rest: its
    # wheels stop, and it neither creeps on nor turns until it fetches more
    paths = TWO_ROBOTS["wait at an edge midpoint"][0]
    inst = Instance(OPEN, [p[0] for p in paths], [p[-1] for p in paths])
    ex = make_executor(Plan.from_cell_paths(paths), inst, RobotModel.testbed(), profile="testbed")
    _step_until(ex, lambda: ex.current[1] == 1)  # its first half-move, confirmed at rest
    assert ex.known[1] == 1  # and it knows of nothing after it yet
    ex.step()  # the motors stop it
    pos, angle, waited = ex.world.positions[1].copy(), ex.world.angles[1], 0
    while ex.known[1] == 1:
        ex.step()
        waited += 1
        assert np.array_equal(ex.world.positions[1], pos) and ex.world.angles[1] == angle
    assert waited >= 10


def test_ideal_is_the_default_bit_for_bit():
    inst = Instance(OPEN, [S, (8, 20)], [(6, 18), (8, 10)])
    plan = Plan.from_cell_paths(
        [[S, (5, 21), (6, 21), (6, 20), (6, 19), (6, 18)], [(8, 20 - k) for k in range(11)]]
    )
    a = execute(plan, inst, None, RandomDelay(0.2, 2.0), 5)
    b = execute(plan, inst, None, RandomDelay(0.2, 2.0), 5, profile="ideal")
    assert np.array_equal(a.finish_times, b.finish_times) and a.steps == b.steps


def test_a_180_degree_turn_of_two_quarter_turns_is_one_turn():
    # a rotation plan turning twice in place: two TURN actions, executed as one 180 turn
    rot = Plan((RobotPath([S, S, S, (5, 23)], [0, 1, 2, 3], [0, 1, 2, 2]),), model="rotation")
    inst = Instance(OPEN, [S], [(5, 23)])
    ex = make_executor(rot, inst, profile="testbed")
    done_at = []
    while not ex.step():
        done_at.append(int(ex.current[0]))
    first = done_at.index(2)  # both turns completed in the same step
    assert done_at[first - 1] == 0
    standard = execute(Plan.from_cell_paths([[S, (5, 23)]]), inst, profile="testbed").aet
    assert ex.finish_times[0] == pytest.approx(standard)
    assert execute(rot, inst, profile="ideal").aet == pytest.approx(9.3, abs=0.051)


def _step_until(ex, cond, limit=2000):
    for _ in range(limit):
        if cond():
            return
        ex.step()
    raise AssertionError("condition never met")


def test_robots_know_only_what_they_fetched_every_ten_steps():
    # robot 1 waits at (5, 20) until robot 0 has left (5, 19), then drives north too
    inst = Instance(OPEN, [(5, 19), (5, 20)], [(5, 15), (5, 18)])
    plan = Plan.from_cell_paths(
        [_north(7)[3:], [(5, 20), (5, 20), (5, 20), (5, 20), (5, 19), (5, 18)]]
    )
    ex = make_executor(plan, inst, profile="testbed")
    assert (ex.known == 0).all()  # nothing fetched yet: every robot holds in step 1
    ex.step()
    assert np.abs(ex.world.velocities).max() == 0.0
    fetches, known = [], ex.known.copy()
    lag = []
    while not ex.step():
        if not np.array_equal(ex.known, known):
            fetches.append(ex.steps)
            known = ex.known.copy()
        lag.append(int(ex.released[1] - ex.known[1]))
        assert (ex.known <= ex.released).all()
    assert fetches and all((s - 1) % 10 == 0 for s in fetches)  # steps 11, 21, ...
    assert max(lag) > 0  # robot 1 did not know of a release for a while
    ideal = execute(plan, inst).finish_times[1]
    assert ex.finish_times[1] > ideal + 0.3  # it waited for its fetches (and rested)


def test_last_move_of_a_drive_is_confirmed_only_at_rest():
    inst = Instance(OPEN, [S], [(5, 20)])
    robot = RobotModel.testbed()
    ex = make_executor(Plan.from_cell_paths([_north(2)]), inst, robot, profile="testbed")
    last = int(ex.num_actions[0]) - 1
    _step_until(ex, lambda: ex.current[0] > last)
    d = np.hypot(*(ex.world.positions[0] - (5.5, 20.5)))
    assert d <= 0.02 and ex.world.speeds[0] <= 0.1 * robot.max_speed
    assert ex.finished[0] and ex.finish_times[0] == pytest.approx(ex.time)


def test_load_keeps_the_profile_and_control_law():
    inst = Instance(OPEN, [S], [(5, 21)])
    ex = make_executor(Plan.from_cell_paths([_north(1)]), inst, profile="testbed")
    law = ex.controller.law
    two = Instance(OPEN, [S, (8, 20)], [(5, 21), (8, 19)])
    from mapf_gym.adg import build_adg

    plan2 = Plan.from_cell_paths([_north(1), [(8, 20), (8, 19)]])
    ex.load(build_adg(plan2, two))
    assert ex.controller.num_robots == 2 and ex.controller.law is law
    assert ex.controller.robot.max_acceleration == RobotModel().max_acceleration
    while not ex.step():
        pass
    assert ex.finish_times == pytest.approx([3.3, 3.3], abs=0.2)


def test_start_on_goal_finishes_at_once_under_testbed():
    inst = Instance(OPEN, [S, (8, 20)], [S, (8, 19)])  # SMART hangs on the first robot
    res = execute(Plan.from_cell_paths([[S], [(8, 20), (8, 19)]]), inst, profile="testbed")
    assert res.status == "completed" and res.finish_times[0] == 0.0


def test_executor_refuses_an_unknown_profile():
    inst = Instance(OPEN, [S], [(5, 21)])
    ex = make_executor(Plan.from_cell_paths([_north(1)]), inst)
    with pytest.raises(Exception, match="unknown execution profile 'smart'"):
        ADGExecutor(ex.world, ex.adg, ex.controller, profile="smart")
