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


def test_held_robot_stalls_execution_and_is_named():
    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    ex = make_executor(plan, inst, stall_time=5.0)
    hold = np.array([True, False])
    steps = 0
    while not ex.step(hold=hold):
        steps += 1
        assert steps < 10_000
    assert ex.status == "stalled"
    assert ex.stalled_robots == (0,)
    assert "robot 0 is stuck" in ex.message and "1 robots wait" in ex.message
    assert ex.waiting_on(1) and ex.waiting_on(1)[0][0] == 0
    assert 5.0 <= ex.time <= 8.0  # robot 1 drives up to robot 0 first, then waits 5 s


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


def test_stall_not_hidden_by_disturbance_jitter():
    from mapf_gym.sim.uncertainty import ActuationDisturbance

    inst = _row_instance([(1, 0), (0, 0)], [(5, 0), (4, 0)], [1, 1])
    plan = Plan.from_cell_paths(
        [
            [(1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
            [(0, 0), (0, 0), (1, 0), (2, 0), (3, 0), (4, 0)],
        ]
    )
    ex = make_executor(plan, inst, uncertainty=ActuationDisturbance(0.05), seed=0, stall_time=5.0)
    while not ex.step(hold=np.array([True, False])):
        pass
    assert ex.status == "stalled" and ex.time < 30.0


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
