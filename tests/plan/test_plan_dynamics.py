"""Tests of the dynamic-feasibility check of continuous plans (validate(..., robot=...))."""

import numpy as np
import pytest

from mapf_gym.errors import InvalidPlanError
from mapf_gym.maps import GridMap, Instance, random_instance
from mapf_gym.plan import Plan, RobotPath, check_plan, parse_plan, validate
from mapf_gym.plan.io import format_plan
from mapf_gym.planners import get
from mapf_gym.robot import RobotModel

ROBOT = RobotModel()
OPEN = GridMap.from_ascii("....\n....\n....")


def kino(*paths):
    return Plan(tuple(paths), model="kinodynamic")


def test_reviewer_counter_example_is_infeasible():
    instance = Instance(OPEN, [(0, 0)], [(2, 0)], [1])
    plan = kino(RobotPath([[0, 0], [1, 0], [2, 0]], [0, 0.1, 0.2]))
    assert validate(plan, instance).valid  # robot=None: occupancy only, as documented
    errs = validate(plan, instance, robot=ROBOT).errors
    assert len(errs) == 1
    e = errs[0]
    assert e.startswith("robot 0: straight run (0, 0) -> (2, 0) (2 cells)")
    assert "from time 0 to 0.2" in e and f"at least {ROBOT.move_time(2):g} s" in e
    with pytest.raises(InvalidPlanError, match="straight run"):
        check_plan(plan, instance, robot=ROBOT)


def test_straight_run_boundary_and_what_ends_a_run():
    instance = Instance(OPEN, [(0, 0)], [(3, 0)], [1])
    t2, t3 = ROBOT.move_time(2), ROBOT.move_time(3)
    cells = [[0, 0], [1, 0], [2, 0], [3, 0]]
    exact = kino(RobotPath(cells, [0, t3 / 3, t2, t3]))  # intermediate times are free
    assert validate(exact, instance, robot=ROBOT).valid
    fast = kino(RobotPath(cells, [0, 1, 2, t3 - 1e-3]))
    assert "3 cells" in validate(fast, instance, robot=ROBOT).errors[0]
    # a wait ends a run: then each part is rest-to-rest on its own
    t1 = ROBOT.move_time(1)
    wait = [[0, 0], [1, 0], [1, 0], [2, 0], [3, 0]]
    ok = kino(RobotPath(wait, [0, t1, t1 + 0.5, t1 + 0.5 + t2 / 2, t1 + 0.5 + t2]))
    assert validate(ok, instance, robot=ROBOT).valid
    short = kino(RobotPath(wait, [0, t1 - 0.01, t1 + 0.5, t1 + 1.0, t1 + 0.5 + t2]))
    errs = validate(short, instance, robot=ROBOT).errors
    assert len(errs) == 1 and "(0, 0) -> (1, 0) (1 cell) from time 0" in errs[0]


def test_turns_with_headings():
    instance = Instance(OPEN, [(1, 1)], [(1, 1)], [0])
    quarter, half = ROBOT.quarter_turns_time(1), ROBOT.quarter_turns_time(2)
    good = kino(RobotPath([[1, 1]] * 3, [0, quarter, quarter + half], [0, 3, 1]))
    assert validate(good, instance, robot=ROBOT).valid
    bad = kino(RobotPath([[1, 1]] * 3, [0, quarter - 0.1, quarter + half - 0.2], [0, 3, 1]))
    errs = validate(bad, instance, robot=ROBOT).errors
    assert len(errs) == 2
    assert errs[0].startswith("robot 0: turn 0->3 at (1, 1) from time 0 takes 2.9 s")
    assert "turn 3->1" in errs[1] and f"at least {half:g} s" in errs[1]


def test_turns_without_headings_come_from_the_moves():
    t1, quarter = ROBOT.move_time(1), ROBOT.quarter_turns_time(1)
    instance = Instance(OPEN, [(0, 0)], [(1, 1)], [1])  # faces east
    # east, then a turn to south in (1, 0) while waiting there, then south
    cells = [[0, 0], [1, 0], [1, 0], [1, 1]]
    ok = kino(RobotPath(cells, [0, t1, t1 + quarter, 2 * t1 + quarter]))
    assert validate(ok, instance, robot=ROBOT).valid
    rushed = kino(RobotPath(cells, [0, t1, t1 + 1, 2 * t1 + 1]))
    errs = validate(rushed, instance, robot=ROBOT).errors
    assert errs == [
        f"robot 0: turns from heading 1 to 2 at (1, 0) between time {t1:g} and {t1 + 1:g} "
        f"(1 s), the robot needs at least {quarter:g} s"
    ]
    # no wait at all at the corner: the turn takes no time
    corner = kino(RobotPath([[0, 0], [1, 0], [1, 1]], [0, t1, 2 * t1]))
    assert "turns from heading 1 to 2" in validate(corner, instance, robot=ROBOT).errors[0]
    # the start heading counts: an instance without headings means north
    north = Instance(OPEN, [(0, 0)], [(1, 0)])
    east_now = kino(RobotPath([[0, 0], [1, 0]], [0, t1]))
    assert "heading 0 to 1 at (0, 0)" in validate(east_now, north, robot=ROBOT).errors[0]
    east_later = kino(RobotPath([[0, 0], [0, 0], [1, 0]], [0, quarter, quarter + t1]))
    assert validate(east_later, north, robot=ROBOT).valid


def test_the_robot_model_sets_the_limits():
    instance = Instance(OPEN, [(0, 0)], [(2, 0)], [1])
    plan = kino(RobotPath([[0, 0], [1, 0], [2, 0]], [0, 1.5, 3.0]))
    assert not validate(plan, instance, robot=ROBOT).valid
    fast = RobotModel(max_speed=2.0, max_acceleration=4.0, max_deceleration=4.0)
    assert validate(plan, instance, robot=fast).valid


def test_grid_plans_ignore_the_robot():
    instance = Instance(OPEN, [(0, 0)], [(2, 0)], [1])
    plan = Plan((RobotPath.from_cells([(0, 0), (1, 0), (2, 0)]),), model="standard")
    assert validate(plan, instance, robot=ROBOT).valid


def test_max_errors_bounds_dynamic_errors():
    grid = GridMap.from_ascii("\n".join(["....."] * 5))
    instance = Instance(grid, [(0, y) for y in range(5)], [(4, y) for y in range(5)], [1] * 5)
    paths = [RobotPath([[x, y] for x in range(5)], np.arange(5) * 0.1) for y in range(5)]
    assert len(validate(kino(*paths), instance, robot=ROBOT).errors) == 5
    assert len(validate(kino(*paths), instance, max_errors=2, robot=ROBOT).errors) == 2


def test_real_kinodynamic_plans_are_feasible_and_faster_ones_are_not():
    grid = GridMap.from_ascii("\n".join(["........", ".@@..@..", "........", "..@@...."]))
    checked = 0
    for seed in range(4):
        instance = random_instance(grid, 5, np.random.default_rng(seed), random_headings=True)
        result = get("pp").solve(instance, model="kinodynamic", time_limit=10, seed=seed)
        if result.plan is None:
            continue
        plan = result.plan
        report = validate(plan, instance, robot=ROBOT)
        assert report.valid, report.errors[:3]
        # written as text the headings are gone: the turns are implied by the moves
        bare = parse_plan(format_plan(plan, "timed", drop_headings=True))
        assert bare.model == "kinodynamic" and bare.paths[0].headings is None
        assert validate(bare, instance, robot=ROBOT).valid
        # the same plan 10 % faster breaks the robot's limits somewhere
        faster = kino(*(RobotPath(p.cells, p.times * 0.9, p.headings) for p in plan.paths))
        if any(len(p) > 1 for p in plan.paths):
            assert not validate(faster, instance, robot=ROBOT).valid
        checked += 1
    assert checked >= 2
