import math

import numpy as np
import pytest

from mapf_gym.execution import ADGExecutor, execute, make_executor
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan, RobotPath
from mapf_gym.robot import RobotModel
from mapf_gym.sim.uncertainty import CommunicationLatency, RandomDelay

ROW = GridMap.from_ascii("......")


def _row_instance(starts, goals, headings):
    return Instance(ROW, starts, goals, headings)


def test_three_straight_cells_drive_without_stopping():
    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    res = execute(Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst)
    assert res.status == "completed"
    expected = RobotModel().straight_time(3.0)  # 7.25 s rest to rest
    assert expected == pytest.approx(7.25)
    assert res.finish_times[0] == pytest.approx(expected, abs=0.3)
    assert res.aet == res.makespan == res.finish_times[0]


def test_turn_then_move_adds_the_turn_time():
    north = execute(
        Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]),
        _row_instance([(0, 0)], [(3, 0)], [0]),
    )
    east = execute(
        Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]),
        _row_instance([(0, 0)], [(3, 0)], [1]),
    )
    assert north.aet - east.aet == pytest.approx(3.0, abs=0.3)


def test_waits_in_the_plan_do_not_stop_a_free_robot():
    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    plan = Plan.from_cell_paths([[(0, 0), (1, 0), (1, 0), (1, 0), (2, 0), (3, 0)]])
    assert execute(plan, inst).aet == pytest.approx(7.25, abs=0.3)


def test_follower_waits_for_leader_without_contact():
    # robot 1 follows robot 0 along the row, one cell behind
    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    res = execute(plan, inst)
    assert res.status == "completed" and res.contacts == 0
    assert res.min_separation >= 0.35
    assert res.finish_times[1] > res.finish_times[0] - 1.0


def test_crossing_robots_take_turns_at_the_shared_cell():
    grid = GridMap.from_ascii("""
        @.@
        ...
        @.@
    """)
    inst = Instance(grid, [(0, 1), (1, 0)], [(2, 1), (1, 2)], [1, 2])
    # robot 0 crosses (1,1) at t=1..2, robot 1 enters it at t=3 after waiting
    plan = Plan.from_cell_paths(
        [[(0, 1), (1, 1), (2, 1)], [(1, 0), (1, 0), (1, 0), (1, 1), (1, 2)]]
    )
    res = execute(plan, inst)
    assert res.status == "completed" and res.contacts == 0 and res.min_separation >= 0.35


def test_same_seed_same_aet_bit_for_bit_and_seed_matters():
    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    model = RandomDelay(0.5, 2.0)
    a = execute(plan, inst, uncertainty=model, seed=3)
    b = execute(plan, inst, uncertainty=model, seed=3)
    assert a.aet == b.aet and np.array_equal(a.finish_times, b.finish_times)
    others = {execute(plan, inst, uncertainty=model, seed=s).aet for s in range(4, 8)}
    assert len(others | {a.aet}) > 1
    assert a.aet > execute(plan, inst).aet


def test_latency_delays_others_but_not_the_robot_itself():
    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    base = execute(plan, inst)
    late = execute(plan, inst, uncertainty=CommunicationLatency(2.0), seed=0)
    assert late.status == "completed" and late.contacts == 0
    assert late.finish_times[0] == pytest.approx(base.finish_times[0])
    assert late.finish_times[1] > base.finish_times[1] + 1.0


def test_held_robot_is_not_blamed_and_the_run_ends_by_timeout():
    plan, inst = _follow_plan()
    ex = make_executor(plan, inst, stall_time=5.0, max_time=30.0)
    hold = np.array([True, False])
    while not ex.step(hold=hold):
        pass
    assert ex.status == "timeout" and ex.time == pytest.approx(30.0)  # not stalled at ~5 s
    assert ex.stalled_robots == () and ex.policy_held.tolist() == [True, False]
    assert "stuck" not in ex.message
    assert "the policy holds robot 0 (in action 0 of 8)" in ex.message
    assert "1 robot waits for it" in ex.message
    assert ex.waiting_on(1) and ex.waiting_on(1)[0][0] == 0


@pytest.mark.parametrize("how", ["hold", "speed_scale"])
def test_policy_stopping_everyone_forever_ends_as_timeout(how):
    plan, inst = _follow_plan()
    ex = make_executor(plan, inst, stall_time=2.0, max_time=15.0)
    kwargs = {"hold": np.ones(2, bool)} if how == "hold" else {"speed_scale": np.zeros(2)}
    while not ex.step(**kwargs):
        pass
    assert ex.status == "timeout" and ex.time == pytest.approx(15.0)
    assert ex.stalled_robots == () and "the policy holds robot 0" in ex.message


def test_released_hold_resumes_and_completes():
    plan, inst = _follow_plan()
    ex = make_executor(plan, inst, stall_time=5.0)
    hold = np.array([True, True])
    while ex.time < 20.0:  # four stall times held
        assert not ex.step(hold=hold)
    while not ex.step(hold=np.zeros(2, bool)):
        pass
    assert ex.status == "completed" and ex.finish_times.min() > 20.0


def test_slow_policy_stretches_the_stall_clock():
    # a turn at a tenth of the speed takes 30 s without progress: longer than stall_time
    inst = _row_instance([(0, 0)], [(1, 0)], [0])
    ex = make_executor(Plan.from_cell_paths([[(0, 0), (1, 0)]]), inst, stall_time=10.0)
    while not ex.step(speed_scale=np.array([0.1])):
        pass
    assert ex.status == "completed" and ex.finish_times[0] > 30.0


def _walled_executor(**kw):
    """Robot 0 drives into a wall at (3, 0) its ADG does not know of; robot 1 has no actions."""
    from mapf_gym.adg import build_adg
    from mapf_gym.sim import MotionController, World

    inst = _row_instance([(0, 0), (5, 0)], [(4, 0), (5, 0)], [1, 1])
    plan = Plan.from_cell_paths([[(x, 0) for x in range(5)], [(5, 0)]])
    world = World(GridMap.from_ascii("...@.."))
    ctrl = MotionController(world.robot, 2)
    return ADGExecutor(world, build_adg(plan, inst), ctrl, stall_time=5.0, **kw)


@pytest.mark.parametrize("jitter", [False, True])
def test_real_stall_is_detected_and_blamed_also_with_others_held(jitter):
    from mapf_gym.sim.uncertainty import ActuationDisturbance

    kw = {"uncertainty": ActuationDisturbance(0.05), "rng": np.random.default_rng(0)}
    ex = _walled_executor(**(kw if jitter else {}))
    while not ex.step(hold=np.array([False, True])):  # the policy holds robot 1 (no work)
        pass
    assert ex.status == "stalled" and ex.time < 15.0  # jitter does not hide it
    assert ex.stalled_robots == (0,) and "robot 0 is stuck in action 4" in ex.message
    assert "policy" not in ex.message


def test_stall_while_a_busy_robot_was_held_says_so():
    ex = _walled_executor()
    while not ex.step():
        pass
    unheld = ex.time  # robot 0 reaches the wall at about 5 s and stalls 5 s later
    ex.reset()
    while ex.time < 8.0:
        assert not ex.step()
    for _ in range(100):  # a 10 s hold of the busy robot 0 stops the stall clock
        assert not ex.step(hold=np.array([True, False]))
    while not ex.step():
        pass
    assert ex.status == "stalled" and ex.stalled_robots == (0,)
    assert ex.time == pytest.approx(unheld + 10.0)
    assert "not counting the time the policy held robots back" in ex.message


def test_reset_with_seed_reproduces_a_fresh_run():
    plan, inst = _follow_plan()
    model = RandomDelay(0.3, 3.0) + CommunicationLatency(0.5, 0.4)
    fresh = execute(plan, inst, uncertainty=model, seed=7)
    ex = make_executor(plan, inst, uncertainty=model, seed=1)
    while not ex.step():
        pass
    assert ex.finish_times.tolist() != fresh.finish_times.tolist()
    for seed in (7, np.random.default_rng(7)):
        ex.reset(seed=seed)
        while not ex.step():
            pass
        assert ex.finish_times.tolist() == fresh.finish_times.tolist()
    from mapf_gym.errors import ConfigError

    for bad in (-1, 2.5, "7", True):
        with pytest.raises(ConfigError, match="seed"):
            ex.reset(seed=bad)


def test_timeout_and_speed_scale_hook():
    inst = _row_instance([(0, 0)], [(5, 0)], [1])
    plan = Plan.from_cell_paths([[(x, 0) for x in range(6)]])
    assert execute(plan, inst, max_time=3.0).status == "timeout"
    ex = make_executor(plan, inst)
    while not ex.step(speed_scale=np.array([0.5])):
        pass
    assert ex.status == "completed"
    assert ex.finish_times[0] > execute(plan, inst).aet + 3.0


def test_observable_state_and_reset():
    inst = _row_instance([(0, 0)], [(3, 0)], [0])
    ex = make_executor(Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst)
    assert isinstance(ex, ADGExecutor)
    assert ex.current.tolist() == [0] and ex.num_actions.tolist() == [7]  # turn + 3 x 2 halves
    assert ex.released.tolist() == [7] and ex.progress.tolist() == [0.0]
    for _ in range(40):  # 4 s: the turn (3 s) is done, the drive has begun
        ex.step()
    assert ex.current[0] >= 1 and not ex.finished[0]
    ex.reset()
    assert ex.time == 0.0 and ex.current.tolist() == [0] and ex.status is None
    while not ex.step():
        pass
    assert ex.finished.all() and ex.progress.tolist() == [1.0]


def test_trajectory_recording():
    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    res = execute(
        Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst, record=True, record_rate=5.0
    )
    traj = res.trajectory
    assert traj is not None and traj.num_robots == 1
    assert traj.times[0] == 0.0 and traj.times[-1] == pytest.approx(res.sim_time)
    assert np.all(np.diff(traj.times) > 0) and np.diff(traj.times)[:5] == pytest.approx(0.2)
    np.testing.assert_allclose(traj.positions[-1, 0], [3.5, 0.5], atol=0.03)
    assert traj.finished[-1, 0] and not traj.finished[0, 0]
    assert (
        execute(
            Plan.from_cell_paths([[(0, 0), (0, 0)]]), _row_instance([(0, 0)], [(0, 0)], [1])
        ).trajectory
        is None
    )


def test_robot_without_actions_finishes_at_zero():
    inst = _row_instance([(0, 0), (2, 0)], [(0, 0), (3, 0)], [1, 1])
    res = execute(Plan.from_cell_paths([[(0, 0)], [(2, 0), (3, 0)]]), inst)
    assert res.finish_times[0] == 0.0 and res.status == "completed"


def test_rotation_and_kinodynamic_plans_execute():
    inst = _row_instance([(0, 0)], [(2, 0)], [0])
    rot = Plan(
        (RobotPath([(0, 0), (0, 0), (1, 0), (2, 0)], [0, 1, 2, 3], [0, 1, 1, 1]),), model="rotation"
    )
    kino = Plan(
        (RobotPath([(0, 0), (0, 0), (1, 0), (2, 0)], [0.0, 3.0, 5.25, 6.25 + 1.0], [0, 1, 1, 1]),),
        model="kinodynamic",
    )
    for plan in (rot, kino):
        res = execute(plan, inst)
        assert res.status == "completed"
        assert res.aet == pytest.approx(3.0 + RobotModel().straight_time(2.0), abs=0.3)


def test_result_dict_has_features():
    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    d = execute(Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst).to_dict()
    assert d["status"] == "completed" and d["contacts"] == 0 and math.isfinite(d["aet"])
    assert "num_type2_edges" in d or len(d) > 16


def test_speed_noise_overshoot_still_turns_and_finishes():
    from mapf_gym.sim.uncertainty import ActuationDisturbance, SpeedNoise

    grid = GridMap.from_ascii("""
        .....
        .....
    """)
    inst = Instance(grid, [(0, 0)], [(4, 1)], [1])
    plan = Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 1)]])
    for model in (
        SpeedNoise(0.3, correlation_time=5.0),
        ActuationDisturbance(0.01),
        SpeedNoise(0.1) + ActuationDisturbance(0.01) + CommunicationLatency(0.5),
    ):
        for seed in range(3):
            res = execute(plan, inst, uncertainty=model, seed=seed)
            assert res.status == "completed", (model, seed, res.message)


def test_collect_result_of_a_stepped_executor():
    from mapf_gym.execution import collect_result

    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    ex = make_executor(Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst)
    for _ in range(10):
        ex.step()
    partial = collect_result(ex, wall_time=0.0)
    assert partial.status == "timeout" and "while running" in partial.message
    assert partial.num_finished == 0 and partial.sim_time == pytest.approx(1.0)
    while not ex.step():
        pass
    done = collect_result(ex, wall_time=0.1, seed=5)
    assert done.completed and done.seed == 5 and done.aet == pytest.approx(7.25, abs=0.3)


def test_policy_hook_rejects_wrong_shapes():
    from mapf_gym.errors import ConfigError

    inst = _row_instance([(0, 0)], [(3, 0)], [1])
    ex = make_executor(Plan.from_cell_paths([[(0, 0), (1, 0), (2, 0), (3, 0)]]), inst)
    with pytest.raises(ConfigError, match="hold"):
        ex.step(hold=np.array([True, False]))
    with pytest.raises(ConfigError, match="speed_scale"):
        ex.step(speed_scale=np.array([np.nan]))


def _follow_plan():
    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    return plan, inst


def test_executors_sharing_one_model_are_independent():
    from mapf_gym.execution import run_executor

    plan, inst = _follow_plan()
    model = RandomDelay(0.3, 3.0) + CommunicationLatency(0.5, 0.4)
    fresh = {s: execute(plan, inst, uncertainty=model, seed=s) for s in (1, 2)}
    assert fresh[1].aet != fresh[2].aet  # the seeds matter, so a mix-up would show
    e1 = make_executor(plan, inst, uncertainty=model, seed=1)
    e2 = make_executor(plan, inst, uncertainty=model, seed=2)  # built before e1 runs
    assert e1.uncertainty is not model and e1.uncertainty is not e2.uncertainty
    assert e1.uncertainty is e1.world.uncertainty
    for ex, s in ((e1, 1), (e2, 2)):
        res = run_executor(ex, seed=s)
        assert res.status == "completed" and res.aet == fresh[s].aet
        assert np.array_equal(res.finish_times, fresh[s].finish_times)
    # stepping both at once, interleaved, changes nothing either
    e1.reset(seed=1)
    e2.reset(seed=2)
    done = [False, False]
    while not all(done):
        done = [e1.step(), e2.step()]
    assert e1.finish_times.tolist() == fresh[1].finish_times.tolist()
    assert e2.finish_times.tolist() == fresh[2].finish_times.tolist()
    assert not hasattr(model, "rng")  # the template itself is never reset


def test_executor_accepts_the_worlds_template_and_rejects_another_model():
    from mapf_gym.adg import build_adg
    from mapf_gym.errors import ConfigError
    from mapf_gym.sim import MotionController, World

    plan, inst = _follow_plan()
    model = RandomDelay(0.3, 3.0)
    adg = build_adg(plan, inst)
    world = World(inst.grid, uncertainty=model)
    rng = np.random.default_rng(0)
    ex = ADGExecutor(world, adg, MotionController(RobotModel(), 2), model, rng)
    assert ex.uncertainty is world.uncertainty
    with pytest.raises(ConfigError, match="another uncertainty"):
        ADGExecutor(world, adg, MotionController(RobotModel(), 2), RandomDelay(0.3, 3.0), rng)


def test_make_executor_rejects_bad_seeds_before_running():
    from mapf_gym.errors import ConfigError

    plan, inst = _follow_plan()
    for bad in (-1, 1.5, None, True):
        with pytest.raises(ConfigError, match="seed must be an int >= 0"):
            make_executor(plan, inst, uncertainty=RandomDelay(0.1, 1.0), seed=bad)
