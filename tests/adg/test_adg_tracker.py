"""ADGTracker: released ranges, O(out-degree) completion, errors, and safe full executions."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.adg import build_adg
from mapf_gym.errors import ExecutionError
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan


def _following():
    plan = Plan.from_cell_paths([[(1, 0), (2, 0), (3, 0)], [(0, 0), (1, 0), (2, 0)]])
    inst = Instance(GridMap.from_ascii("...."), [(1, 0), (0, 0)], [(3, 0), (2, 0)], [1, 1])
    return build_adg(plan, inst)


def test_released_and_complete_following():
    adg = _following()  # edges r0:0 -> r1:1, r0:1 -> r1:2, r0:2 -> r1:3
    tr = adg.tracker()
    assert tr.released(0) == range(0, 4)
    assert tr.released(1) == range(0, 1)
    assert tr.frontier.tolist() == [4, 1] and tr.next_action.tolist() == [0, 0]
    assert tr.waiting_on(1) == [(0, 0)]
    assert tr.blocked_robots().tolist() == []
    tr.complete(1, 0)
    assert tr.released(1) == range(1, 1) and tr.blocked_robots().tolist() == [1]
    with pytest.raises(ExecutionError, match="not released; it waits on robot 0 action 0"):
        tr.complete(1, 1)
    with pytest.raises(ExecutionError, match="next action is 0"):
        tr.complete(0, 2)
    for bad in (-1, 2):
        with pytest.raises(ExecutionError, match=f"robot {bad} does not exist"):
            tr.complete(bad, 0)
        with pytest.raises(ExecutionError, match=f"robot {bad} does not exist"):
            tr.released(bad)
    snapshot = tr.copy()
    tr.complete(0, 0)
    tr.complete(0, 1)
    assert tr.released(1) == range(1, 3) and tr.frontier.tolist() == [4, 3]
    assert snapshot.released(1) == range(1, 1)  # the copy is independent
    for a in (2, 3):
        tr.complete(0, a)
    assert tr.robot_done(0) and not tr.done
    with pytest.raises(ExecutionError, match="completed all its 4 actions"):
        tr.complete(0, 4)
    for a in (1, 2, 3):
        tr.complete(1, a)
    assert tr.done and tr.num_completed == 8
    assert adg.tracker().released(1) == range(0, 1)  # a fresh tracker starts over


def _run(adg, rng, dense=None):
    """Complete every action, picking a random robot with released actions each time."""
    tr = adg.tracker()
    done = np.zeros(adg.num_actions, dtype=bool)
    preds: dict[int, list[int]] = {}
    for p, q in dense or ():
        preds.setdefault(q, []).append(p)
    steps = 0
    while not tr.done:
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        assert len(ready), "deadlock: nothing released"
        r = int(rng.choice(ready))
        rel = tr.released(r)
        assert rel.start == tr.next_action[r] and rel.stop == tr.frontier[r]
        for a in list(rel)[: int(rng.integers(1, len(rel) + 1))]:
            g = adg.global_index(r, a)
            assert all(done[p] for p in preds.get(g, ())), "released before a dependency"
            tr.complete(r, a)
            done[g] = True
            steps += 1
    assert steps == adg.num_actions and done.all()


def test_random_executions_respect_every_dense_pair(brute, shared):
    plan, inst = brute.load_smart(shared, "maze-32-32-4-random-1-50.paths.txt")
    adg = build_adg(plan, inst)
    dense = brute.dense_pairs(adg)
    for seed in range(3):
        _run(adg, np.random.default_rng(seed), dense)


def test_large_plan_executes_to_the_end(brute, shared):
    plan, inst = brute.load_smart(shared, "warehouse-10-20-10-2-1-random-1-100.paths.txt")
    _run(build_adg(plan, inst), np.random.default_rng(7))
