"""ADGTracker's batch path (deliver), mixed with complete(), and the executor's use of it."""

import copy
import pickle

import numpy as np
import pytest

from mapf_gym.adg import ADGTracker, build_adg
from mapf_gym.errors import ExecutionError
from mapf_gym.execution import make_executor
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan
from mapf_gym.sim.uncertainty import CommunicationLatency


def _state():
    # robot 0: actions 0..3, robot 1: 4..6, robot 2: 7
    # edges: 5 -> 1 (robot 0's action 1 waits for robot 1's action 1), 0 -> 4, 2 -> 7, 6 -> 7
    return ADGTracker.from_edges(
        np.array([0, 4, 7, 8]), np.array([5, 0, 2, 6]), np.array([1, 4, 7, 7])
    )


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
    assert s.waiting_on(2) == [(1, 2)]  # global action 7 waits on global 6
    assert s.deliver(np.array([6])).tolist() == [2]
    assert s.released_end.tolist() == [4, 7, 8]


def test_long_free_runs_advance_past_the_window():
    n = 100
    s = ADGTracker.from_edges(np.array([0, n, n + 1]), np.array([n]), np.array([n - 1]))
    assert s.released_end.tolist() == [n - 1, n + 1]
    s.deliver(np.array([n]))
    assert s.released_end.tolist() == [n, n + 1]


def test_reset_forgets_deliveries():
    s = _state()
    s.deliver(np.array([0, 5]))
    s.reset()
    assert s.released_end.tolist() == [1, 4, 7]
    assert not s.delivered.any()


# ---- the batch path and the per-action path over one state ---------------------------------


def _reference(adg, done):
    """Released ends, next actions and pending counts recomputed from the completed set."""
    pending = np.diff(adg.in_ptr) - np.bincount(
        adg.type2_dst[done[adg.type2_src]], minlength=adg.num_actions
    )
    first, ends = adg.offsets[:-1], adg.offsets[1:]
    blocked = np.append(np.flatnonzero(pending > 0), adg.num_actions)
    front = np.minimum(blocked[np.searchsorted(blocked, first)], ends)
    todo = np.append(np.flatnonzero(~done), adg.num_actions)
    nxt = np.minimum(todo[np.searchsorted(todo, first)], ends)
    return front, nxt, pending


def test_mixed_complete_and_out_of_order_deliver_agree_with_a_recount(brute, shared):
    plan, inst = brute.load_smart(shared, "maze-32-32-4-random-1-50.paths.txt")
    adg = build_adg(plan, inst)
    rng = np.random.default_rng(3)
    tr, done, ops = adg.tracker(), np.zeros(adg.num_actions, dtype=bool), 0
    while not tr.done:
        before = tr.released_end.copy()
        free = np.flatnonzero((np.arange(adg.num_actions) < before[adg.robot]) & ~done)
        if rng.random() < 0.5:  # a batch of released actions, robots' actions in any order
            batch = rng.permutation(free)[: int(rng.integers(1, 40))]
            grew = tr.deliver(batch)
            done[batch] = True
            after, _, _ = _reference(adg, done)
            assert grew.tolist() == np.flatnonzero(after > before).tolist()
        else:  # per action: the next action of a robot that has one released
            ready = tr.blocked_robots()
            r = int(rng.choice(np.flatnonzero(tr.frontier > tr.next_action)))
            assert r not in ready.tolist()
            a = tr.released(r).start
            tr.complete(r, a)
            done[adg.global_index(r, a)] = True
        ops += 1
        front, nxt, pending = _reference(adg, done)
        assert tr.released_end.tolist() == front.tolist()
        assert (tr.next_action + adg.offsets[:-1]).tolist() == nxt.tolist()
        assert tr.pending.tolist() == pending.tolist()
        assert tr.delivered.tolist() == done.tolist()
        assert tr.num_completed == int(done.sum())
    assert done.all() and ops > 10


def test_deliver_refuses_bad_actions_and_keeps_the_earlier_ones():
    s = _state()
    with pytest.raises(ExecutionError, match=r"robot 2 action 0 \(global 7\).*waits on robot 0"):
        s.deliver(np.array([0, 7]))
    assert s.delivered.tolist()[:1] == [True] and s.released_end.tolist() == [1, 7, 7]
    with pytest.raises(ExecutionError, match="already reported complete"):
        s.deliver(np.array([4, 4]))
    with pytest.raises(ExecutionError, match="action 8 .*does not exist"):
        s.deliver(np.array([8]))
    with pytest.raises(ExecutionError, match="must be integers"):
        s.deliver(np.array([1.0]))
    with pytest.raises(ExecutionError, match="next action is 1"):  # 4 went in above
        s.complete(1, 0)
    assert s.num_completed == 2 and s.deliver(np.zeros(0, dtype=np.int64)).tolist() == []
    with pytest.raises(ValueError, match="read-only"):
        s.released_end[0] = 3
    with pytest.raises(ExecutionError, match="bad action 9"):
        ADGTracker.from_edges(np.array([0, 2, 3]), np.array([9]), np.array([0]))


def test_complete_after_out_of_order_deliveries_skips_what_arrived():
    s = ADGTracker.from_edges(np.array([0, 4]), np.zeros(0, np.int64), np.zeros(0, np.int64))
    s.deliver(np.array([2, 1]))
    assert s.next_action.tolist() == [0] and s.released(0) == range(0, 4)
    s.complete(0, 0)
    assert s.next_action.tolist() == [3] and not s.done
    snapshot = s.copy()
    s.deliver(np.array([3]))
    assert s.done and s.robot_done(0) and not snapshot.done
    snapshot.complete(0, 3)
    assert snapshot.done and snapshot.num_completed == 4


def test_pickled_and_deep_copied_trackers_carry_on_independently():
    s = _state()
    s.deliver(np.array([0]))
    s.complete(1, 0)
    for twin in (pickle.loads(pickle.dumps(s)), copy.deepcopy(s)):
        assert twin.released_end.tolist() == [1, 7, 7] and twin.next_action.tolist() == [1, 1, 0]
        twin.deliver(np.array([5]))
        twin.complete(0, 1)
        assert twin.released_end.tolist() == [4, 7, 7] and twin.num_completed == 4
    assert s.released_end.tolist() == [1, 7, 7] and s.num_completed == 2


def test_executor_keeps_its_releases_in_the_adg_tracker():
    plan = Plan.from_cell_paths([[(1, 0), (2, 0), (3, 0)], [(0, 0), (1, 0), (2, 0)]])
    inst = Instance(GridMap.from_ascii("...."), [(1, 0), (0, 0)], [(3, 0), (2, 0)], [1, 1])
    ex = make_executor(plan, inst, uncertainty=CommunicationLatency(1.0, 0.5), seed=1)
    assert isinstance(ex.tracker, ADGTracker) and ex.tracker.released(1) == range(0, 1)
    lagged = False
    while not ex.step():
        lagged |= bool((ex.tracker.next_action < ex.current).any())  # completions arrive late
        assert (ex.released >= ex.tracker.frontier).all()
    assert ex.status == "completed" and lagged  # (the last completions may still be on their way)
    ex.reset()
    assert ex.tracker.num_completed == 0 and ex.tracker.released(1) == range(0, 1)
    ex = make_executor(plan, inst)  # no latency: every completion is delivered at once
    while not ex.step():
        assert (ex.tracker.next_action == ex.current).all()
    assert ex.tracker.done and ex.tracker.num_completed == ex.num_actions.sum()
