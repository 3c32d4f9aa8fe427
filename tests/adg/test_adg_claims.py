"""Claims on passing orders: who faces which pass, atomic claims, flips, and safety."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import PairState, build_adg
from mapf_gym.adg.claims import ClaimTracker
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan


def _crossing():
    """Robot 0 drives east through (1, 1); robot 1 later drives south through it."""
    grid = GridMap.from_ascii("...\n...\n...")
    inst = Instance(grid, [(0, 1), (1, 0)], [(2, 1), (1, 2)], [1, 2])
    paths = [[(0, 1), (1, 1), (2, 1)], [(1, 0), (1, 0), (1, 0), (1, 1), (1, 2)]]
    return build_adg(Plan.from_cell_paths(paths), inst)


def _tracker(adg, lookahead=(0, 0)):
    """BTPG states (open bidirectional pairs) with this lookahead; ``None``: all fixed."""
    orders = adg.passing_orders()
    return ClaimTracker(orders if lookahead is None else orders.with_states(True, lookahead))


def test_both_robots_face_the_open_pass_and_both_claims_at_once_serve_the_plans_first():
    adg = _crossing()
    tr = _tracker(adg)
    ps = tr.passes()
    assert ps.pair.tolist() == [0, 0] and ps.side.tolist() == [0, 1]
    assert ps.is_open.all() and ps.legal.all() and ps.rival.tolist() == [1, 0]
    a0, a1 = ps.gate.tolist()
    claimed, changed = tr.claim(np.array([True, True]))
    assert claimed.tolist() == [True, False] and changed.tolist() == [0]
    assert tr.pair_state[0] == PairState.FORWARD
    assert tr.released_end[0] > a0 and tr.released_end[1] <= a1  # only one is let in
    assert (tr.passes().pair == -1).all()  # decided: nobody faces it any more


def test_the_plans_second_robot_claims_early_and_the_first_then_waits():
    adg = _crossing()
    tr = _tracker(adg)
    a0, a1 = tr.passes().gate.tolist()
    claimed, _ = tr.claim(np.array([False, True]))
    assert claimed.tolist() == [False, True] and tr.pair_state[0] == PairState.REVERSED
    assert tr.released_end[1] > a1 and tr.released_end[0] <= a0
    before = (tr.pair_state.copy(), tr.edge_flags(), tr.released_end.copy())
    assert tr.claim(np.array([True, True]))[0].tolist() == [False, False]  # no-ops now
    after = (tr.pair_state, tr.edge_flags(), tr.released_end)
    assert all(np.array_equal(x, y) for x, y in zip(before, after))


@pytest.fixture(scope="module")
def small(brute, shared):
    """ADG of a 20-robot third-party plan."""
    plan, inst = brute.load_smart(shared, "empty-32-32-random-1-20.paths.txt")
    return build_adg(plan, inst)


def test_a_fixed_pair_is_flipped_by_the_second_robots_claim(small):
    """All pairs fixed (forward): a robot waiting at a doorstep for a late first robot."""
    tr = ClaimTracker(small.passing_orders())
    while not tr.done:
        ps = tr.passes()
        assert not ps.is_open.any()
        if ps.legal.any():
            break
        nxt = small.offsets[:-1] + tr.next_action
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        tr.deliver(nxt[ready[::2]] if len(ready) > 1 else nxt[ready])  # some robots lag
    r = int(np.flatnonzero(ps.legal)[0])
    p, gate = int(ps.pair[r]), int(ps.gate[r])
    assert ps.side[r] == 1 - tr.pair_state[p] and tr.released_end[r] == gate
    claimed, changed = tr.claim(ps.legal)
    assert claimed[r] and r in changed.tolist()
    assert tr.pair_state[p] == ps.side[r] and tr.settled(p) and tr.released_end[r] > gate


def _orientations_acyclic(graph, adg, tr, rng):
    """Every open pair oriented at random (three draws), the others as they are: a DAG."""
    o = tr.orders
    opened = np.flatnonzero(tr.pair_state == PairState.OPEN)
    for _ in range(3):
        on = tr.edge_flags()
        back = opened[rng.random(len(opened)) < 0.5]
        fwd = np.setdiff1d(opened, back)
        on[o.pair_edge[back, 0]] = False
        on[o.pair_edge[fwd, 1]] = False
        if not nx.is_directed_acyclic_graph(graph(adg, o, on)):
            return False
    return True


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    ops=st.lists(
        st.tuples(st.integers(0, 2**20 - 1), st.integers(1, 8), st.booleans()),
        min_size=1,
        max_size=30,
    ),
    look=st.sampled_from([(0, 0), (3, 0), (3, 0, 4), None]),  # open pairs, or all fixed
)
def test_any_claims_keep_the_graph_acyclic_and_each_robots_order(small, brute, ops, look):
    """Any sequence of claims, legal or not, interleaved with deliveries, stays safe."""
    adg = small
    tr = _tracker(adg, look)
    n, rng = adg.num_robots, np.random.default_rng(0)
    bits = np.arange(n) % 20
    for pick, batch, everyone in ops:
        want = np.ones(n, dtype=bool) if everyone else ((pick >> bits) & 1).astype(bool)
        legal = tr.passes().legal
        state = (tr.pair_state.copy(), tr.edge_flags())
        claimed, _ = tr.claim(want)
        assert not (claimed & ~want).any() and not (claimed & ~legal).any()
        if not claimed.any():  # illegal claims are no-ops
            assert np.array_equal(state[0], tr.pair_state)
            assert np.array_equal(state[1], tr.edge_flags())
        assert _orientations_acyclic(brute.graph, adg, tr, rng)
        nxt = adg.offsets[:-1] + tr.next_action
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        tr.deliver(nxt[ready[:batch]])
        done = tr.delivered
        for r in range(n):  # each robot's own order: a prefix of its actions is done
            lo, hi = adg.offsets[r], adg.offsets[r + 1]
            assert (
                done[lo : lo + tr.next_action[r]].all()
                and not done[lo:hi][tr.next_action[r] :].any()
            )
    while not tr.done:  # never a deadlock
        nxt = adg.offsets[:-1] + tr.next_action
        ready = tr.frontier > tr.next_action
        assert ready.any(), "deadlock"
        tr.deliver(nxt[ready])
    assert (tr.next_action == np.diff(adg.offsets)).all()
