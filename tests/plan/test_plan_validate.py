"""Tests of mapf_gym.plan.validate on small hand-made instances."""

import pytest

from mapf_gym.errors import ConfigError, InvalidPlanError
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan, RobotPath, check_plan, occupancy_intervals, validate

OPEN = GridMap.from_ascii(
    """
    .....
    .....
    .....
    """
)
WALL = GridMap.from_ascii(
    """
    ..@..
    .....
    """
)


def inst(starts, goals, grid=OPEN, headings=None):
    return Instance(grid, starts, goals, headings)


def plan_of(*paths, model="standard"):
    return Plan(
        tuple(p if isinstance(p, RobotPath) else RobotPath.from_cells(p) for p in paths),
        model=model,
    )


def errors_of(plan, instance, k=0):
    report = validate(plan, instance, k=k)
    assert report.valid == (not report.errors)
    return report.errors


def test_valid_plan_report():
    plan = plan_of([(0, 0), (1, 0), (2, 0), (2, 0)], [(4, 2), (4, 2), (4, 1)], [(0, 2)])
    report = validate(plan, inst([(0, 0), (4, 2), (0, 2)], [(2, 0), (4, 1), (0, 2)]))
    assert report.valid and report.errors == []
    assert (report.soc, report.makespan, report.robots) == (4.0, 2.0, 3)
    report.raise_if_invalid()
    check_plan(plan, inst([(0, 0), (4, 2), (0, 2)], [(2, 0), (4, 1), (0, 2)]))


def test_report_costs_follow_goal_rules():
    # robot 0 waits at its goal (free); robot 1 leaves its goal at t=1 and is back at t=3
    plan = plan_of([(0, 0), (1, 0), (1, 0), (1, 0)], [(3, 1), (3, 2), (4, 2), (3, 2), (3, 1)])
    report = validate(plan, inst([(0, 0), (3, 1)], [(1, 0), (3, 1)]))
    assert report.valid, report.errors
    assert report.soc == 1 + 4 and report.makespan == 4


def test_wrong_start_and_goal_name_robot_and_cells():
    plan = plan_of([(1, 0), (2, 0)])
    errs = errors_of(plan, inst([(0, 0)], [(3, 0)]))
    assert any("robot 0" in e and "(1, 0)" in e and "(0, 0)" in e and "start" in e for e in errs)
    assert any("robot 0" in e and "(2, 0)" in e and "goal (3, 0)" in e for e in errs)


def test_blocked_and_outside_cells():
    blocked = plan_of([(1, 0), (2, 0), (3, 0)])
    errs = errors_of(blocked, inst([(1, 0)], [(3, 0)], WALL))
    assert len(errs) == 1 and "robot 0" in errs[0] and "time 1" in errs[0]
    assert "(2, 0)" in errs[0] and "blocked" in errs[0]
    outside = plan_of([(0, 0), (-1, 0), (0, 0)], [(4, 2), (5, 2), (4, 2)])
    errs = errors_of(outside, inst([(0, 0), (4, 2)], [(0, 0), (4, 2)]))
    assert any("robot 0" in e and "(-1, 0)" in e and "outside the map" in e for e in errs)
    assert any("robot 1" in e and "(5, 2)" in e and "time 1" in e for e in errs)


def test_jump_is_reported_with_both_cells_and_times():
    errs = errors_of(plan_of([(0, 0), (2, 0)]), inst([(0, 0)], [(2, 0)]))
    assert len(errs) == 1
    assert "robot 0" in errs[0] and "jumps" in errs[0]
    assert "(0, 0) at time 0" in errs[0] and "(2, 0) at time 1" in errs[0]
    diagonal = errors_of(plan_of([(0, 0), (1, 1)]), inst([(0, 0)], [(1, 1)]))
    assert "jumps" in diagonal[0]


def test_move_must_take_exactly_one_timestep():
    slow = Plan((RobotPath([(0, 0), (1, 0)], [0, 2]),))
    errs = errors_of(slow, inst([(0, 0)], [(1, 0)]))
    assert len(errs) == 1 and "takes 2 timesteps, expected 1" in errs[0]
    assert "(0, 0) -> (1, 0)" in errs[0] and "time 0" in errs[0]
    # a wait spanning several timesteps is fine (timed files skip repeated timesteps)
    waits = Plan((RobotPath([(0, 0), (0, 0), (1, 0)], [0, 3, 4]),))
    assert errors_of(waits, inst([(0, 0)], [(1, 0)])) == []


def test_times_must_increase_start_at_zero_and_be_whole():
    inst1 = inst([(0, 0)], [(1, 0)])
    same = Plan((RobotPath([(0, 0), (0, 0), (1, 0)], [0, 1, 1]),))
    assert any("time goes from 1 to 1" in e for e in errors_of(same, inst1))
    back = Plan((RobotPath([(0, 0), (0, 0), (1, 0)], [0, 2, 1]),))
    assert any("robot 0: time goes from 2 to 1" in e for e in errors_of(back, inst1))
    late = Plan((RobotPath([(0, 0), (1, 0)], [1, 2]),))
    assert any("first waypoint at time 1, expected 0" in e for e in errors_of(late, inst1))
    frac = Plan((RobotPath([(0, 0), (0, 0), (1, 0)], [0, 0.5, 1.5]),))
    assert any("0.5 is not a whole timestep" in e for e in errors_of(frac, inst1))


def test_plan_robot_count_must_match_instance():
    plan = plan_of([(0, 0), (1, 0), (2, 0)])
    report = validate(plan, inst([(0, 0), (1, 1)], [(2, 0), (1, 1)]))
    assert report.errors == ["plan has 1 robots, instance has 2"]
    # the report still gives the plan's own costs, not zeros
    assert (report.soc, report.makespan, report.robots) == (2.0, 2.0, 1)


def test_vertex_conflict_names_robots_cell_and_time():
    plan = plan_of([(0, 1), (1, 1), (2, 1)], [(1, 0), (1, 1), (1, 2)])
    errs = errors_of(plan, inst([(0, 1), (1, 0)], [(2, 1), (1, 2)]))
    assert len(errs) == 1
    e = errs[0]
    assert e.startswith("vertex conflict") and "robots 0 and 1" in e and "(1, 1)" in e
    assert "time 1" in e


def test_swap_conflict():
    plan = plan_of([(0, 0), (1, 0)], [(1, 0), (0, 0)])
    errs = errors_of(plan, inst([(0, 0), (1, 0)], [(1, 0), (0, 0)]))
    swaps = [e for e in errs if e.startswith("swap conflict")]
    assert len(swaps) == 1
    assert "robots 0 and 1" in swaps[0] and "(0, 0)-(1, 0)" in swaps[0]
    assert "time 0" in swaps[0]


def test_following_is_fine_without_robustness():
    # robot 1 enters (1, 0) as robot 0 leaves it: legal in standard MAPF (k = 0)
    plan = plan_of([(1, 0), (2, 0), (3, 0)], [(0, 0), (1, 0), (2, 0)])
    assert errors_of(plan, inst([(1, 0), (0, 0)], [(3, 0), (2, 0)])) == []


def test_target_conflict_with_a_finished_robot():
    # robot 0 reaches its goal (2, 1) at t=2 and stays; robot 1 crosses it at t=3
    plan = plan_of(
        [(0, 1), (1, 1), (2, 1)],
        [(2, 0), (2, 0), (2, 0), (2, 1), (2, 2)],
    )
    errs = errors_of(plan, inst([(0, 1), (2, 0)], [(2, 1), (2, 2)]))
    assert len(errs) == 1
    assert "robots 0 and 1" in errs[0] and "(2, 1)" in errs[0]
    assert "robot 0 there from time 2 on (it stays at its goal)" in errs[0]
    assert "robot 1 from time 3" in errs[0]
    # crossing before robot 0 arrives is fine
    early = plan_of([(0, 1), (0, 1), (0, 1), (1, 1), (2, 1)], [(2, 0), (2, 1), (2, 2)])
    assert errors_of(early, inst([(0, 1), (2, 0)], [(2, 1), (2, 2)])) == []


def test_robot_that_left_its_goal_can_be_passed_while_away():
    # robot 0 sits on (2, 1), steps away at t=1..2, returns at t=3; robot 1 crosses at t=2
    plan = plan_of(
        [(2, 1), (2, 2), (2, 2), (2, 1)],
        [(1, 1), (1, 1), (2, 1), (3, 1)],
    )
    instance = inst([(2, 1), (1, 1)], [(2, 1), (3, 1)])
    assert errors_of(plan, instance) == []
    assert validate(plan, instance).soc == 3 + 3


def follow(gap):
    """Robot 0 leaves (1, 0) at t=1; robot 1 enters it at t=1+gap (k-robust test case)."""
    r1 = [(1, 2)] + [(1, 1)] * gap + [(1, 0)]
    plan = plan_of([(0, 0), (1, 0), (2, 0)], r1)
    return plan, inst([(0, 0), (1, 2)], [(2, 0), (1, 0)])


@pytest.mark.parametrize(
    "gap, k, ok",
    [
        (1, 0, True),
        (1, 1, False),  # enters one step after robot 0 was there
        (2, 1, True),  # boundary: two steps later is fine for k = 1
        (2, 2, False),
        (3, 2, True),  # boundary for k = 2
        (1, 2, False),
    ],
)
def test_k_robust_conflicts(gap, k, ok):
    plan, instance = follow(gap)
    assert plan[1].cells[gap + 1].tolist() == [1, 0]  # robot 1 enters (1, 0) at t = 1 + gap
    errs = errors_of(plan, instance, k=k)
    assert (errs == []) == ok, errs
    if not ok:
        assert errs[0].startswith(f"{k}-robust conflict") and "(1, 0)" in errs[0]
        assert "robot 0 there until time 1" in errs[0] and f"from time {1 + gap}" in errs[0]


def test_k_must_be_non_negative_number():
    plan, instance = follow(2)
    with pytest.raises(ConfigError):
        validate(plan, instance, k=-1)
    with pytest.raises(ConfigError):
        validate(plan, instance, k=float("nan"))


@pytest.mark.parametrize("k", [float("inf"), float("-inf"), -0.5, "two", None])
def test_k_must_be_finite(k):
    plan, instance = follow(2)
    with pytest.raises(ConfigError, match="k must be"):
        validate(plan, instance, k=k)
    with pytest.raises(ConfigError, match="k must be"):
        check_plan(plan, instance, k=k)


def test_grid_plans_need_a_whole_k_continuous_plans_do_not():
    plan, instance = follow(2)
    with pytest.raises(ConfigError, match=r"whole number of timesteps.*1\.5"):
        validate(plan, instance, k=1.5)
    assert validate(plan, instance, k=2.0).errors != []  # 2.0 is a whole number
    assert validate(plan, instance, k=1.0).valid
    cont = Plan((RobotPath([(0, 0), (1, 0), (2, 0)], [0, 1.75, 2.5]),), model="kinodynamic")
    assert validate(cont, inst([(0, 0)], [(2, 0)]), k=1.5).valid


def rot(cells, headings, times=None):
    return RobotPath(cells, range(len(cells)) if times is None else times, headings)


def test_rotation_turns_and_forward_moves():
    instance = inst([(0, 1)], [(1, 0)], headings=[1])
    # face east, move east, turn left 90 degrees (one step), move north
    good = Plan((rot([(0, 1), (1, 1), (1, 1), (1, 0)], [1, 1, 0, 0]),), model="rotation")
    assert errors_of(good, instance) == []
    assert validate(good, instance).soc == 3


def test_rotation_move_must_face_its_direction():
    instance = inst([(0, 1)], [(1, 1)], headings=[0])
    sideways = Plan((rot([(0, 1), (1, 1)], [0, 0]),), model="rotation")
    errs = errors_of(sideways, instance)
    assert len(errs) == 1 and "robot 0" in errs[0] and "(0, 1) -> (1, 1)" in errs[0]
    assert "forward" in errs[0]
    # turning while moving is not allowed either
    turning = Plan((rot([(0, 1), (1, 1)], [0, 1]),), model="rotation")
    assert any("facing 0->1" in e for e in errors_of(turning, instance))


def test_rotation_turn_rules():
    instance = inst([(2, 1)], [(2, 1)], headings=[0])
    for hd in ([0, 1], [0, 3], [0, 1, 2, 3, 0]):  # 90-degree turns, one step each
        plan = Plan((rot([(2, 1)] * len(hd), hd),), model="rotation")
        assert errors_of(plan, instance) == [], hd
    u_turn = Plan((rot([(2, 1), (2, 1)], [0, 2]),), model="rotation")
    errs = errors_of(u_turn, instance)
    assert len(errs) == 1 and "turn 0->2" in errs[0] and "(2, 1)" in errs[0]
    assert "90-degree turn of one timestep" in errs[0]
    slow = Plan((rot([(2, 1), (2, 1)], [0, 1], [0, 2]),), model="rotation")
    assert any("turn 0->1" in e and "time 0" in e for e in errors_of(slow, instance))


def test_rotation_start_heading_must_match_instance():
    instance = inst([(2, 1)], [(2, 1)], headings=[2])
    errs = errors_of(Plan((rot([(2, 1)], [0]),), model="rotation"), instance)
    assert errs == ["robot 0: starts with heading 0, expected 2"]
    # instances without start headings accept any start heading
    assert errors_of(Plan((rot([(2, 1)], [3]),), model="rotation"), inst([(2, 1)], [(2, 1)])) == []


def test_continuous_turns_may_be_any_quarter_multiple():
    u_turn = Plan((rot([(2, 1), (2, 1)], [0, 2], [0, 2.5]),), model="kinodynamic")
    assert errors_of(u_turn, inst([(2, 1)], [(2, 1)])) == []


def crossing(wait, k=0.0):
    """Robot 0 drives (0,1)->(2,1), holding (1,1) over [0, 4] s; robot 1 crosses (1,1) later."""
    r0 = RobotPath([(0, 1), (1, 1), (2, 1)], [0.0, 2.0, 4.0])
    r1 = RobotPath([(1, 0), (1, 0), (1, 1), (1, 2)], [0.0, wait, wait + 2.0, wait + 4.0])
    plan = Plan((r0, r1), model="kinodynamic")
    return errors_of(plan, inst([(0, 1), (1, 0)], [(2, 1), (1, 2)]), k=k)


def test_continuous_occupancy_rule():
    # robot 1 starts towards (1, 1) at `wait`; robot 0 holds it until reaching (2, 1) at 4 s
    assert crossing(4.0) == []  # boundary: leaves exactly when robot 0 arrives
    errs = crossing(3.9)
    assert len(errs) == 1 and "robots 0 and 1" in errs[0] and "(1, 1)" in errs[0]
    assert "until time 4" in errs[0] and "from time 3.900" in errs[0]
    assert crossing(4.0, k=0.5) != [] and crossing(4.5, k=0.5) == []


def test_continuous_times_need_not_be_whole_or_unit():
    plan = Plan((RobotPath([(0, 0), (1, 0), (2, 0)], [0, 1.75, 2.5]),), model="kinodynamic")
    report = validate(plan, inst([(0, 0)], [(2, 0)]))
    assert report.valid and report.soc == 2.5


def test_occupancy_intervals_grid_and_continuous():
    grid = plan_of([(0, 0), (0, 0), (1, 0)])
    rob, xs, ys, st, en = occupancy_intervals(grid, horizon=10)
    assert rob.tolist() == [0, 0] and xs.tolist() == [0, 1] and ys.tolist() == [0, 0]
    assert st.tolist() == [0, 2] and en.tolist() == [1, 10]
    cont = Plan((RobotPath([(0, 0), (0, 0), (1, 0)], [0, 1, 3]),), model="kinodynamic")
    _, _, _, st, en = occupancy_intervals(cont, horizon=10)
    assert st.tolist() == [float("-inf"), 1] and en.tolist() == [3, 10]
    empty = occupancy_intervals(Plan(()), horizon=1)
    assert all(len(a) == 0 for a in empty)


def test_check_plan_and_max_errors():
    plan = plan_of(*[[(x, 0), (x + 2, 0)] for x in range(3)])
    instance = inst([(x, 0) for x in range(3)], [(x + 2, 0) for x in range(3)])
    with pytest.raises(InvalidPlanError) as info:
        check_plan(plan, instance)
    assert len(info.value.errors) == 3 and "robot 2" in str(info.value)
    assert len(validate(plan, instance, max_errors=2).errors) == 2


def test_empty_plan_is_valid_for_empty_instance():
    report = validate(Plan(()), Instance(OPEN, [], []))
    assert report.valid and report.soc == 0 and report.robots == 0
