"""Switchable passing orders: pairs, BTPG marking, claims, flips and incremental cycle checks."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import PairState, build_adg
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan


def _crossing():
    """Robot 0 drives east through (1, 1); robot 1 later drives south through it."""
    grid = GridMap.from_ascii("...\n...\n...")
    inst = Instance(grid, [(0, 1), (1, 0)], [(2, 1), (1, 2)], [1, 2])
    paths = [[(0, 1), (1, 1), (2, 1)], [(1, 0), (1, 0), (1, 0), (1, 1), (1, 2)]]
    return build_adg(Plan.from_cell_paths(paths), inst)


def test_crossing_pair_is_bidirectional_and_first_ready_takes_it():
    adg = _crossing()
    orders = adg.passing_orders()
    centre = 1 * 3 + 1
    pairs = np.flatnonzero(orders.pair_loc == centre)
    assert len(pairs) == 1 and orders.bidirectional[pairs[0]]
    p = int(pairs[0])
    tr = orders.with_states(True, (0, 0)).tracker()  # claim only at the doorstep
    assert tr.pair_state[p] == PairState.OPEN
    a0, a1 = orders.pair_arrive[p].tolist()
    # robot 1 reaches the doorstep first (robot 0 has not moved): it takes the pass
    tr.deliver(np.arange(adg.offsets[1], a1))
    assert tr.pair_state[p] == PairState.REVERSED
    assert tr.released_end[1] > a1 and tr.released_end[0] <= a0  # robot 0 must wait
    tr.deliver(np.arange(adg.offsets[0], a0))
    assert tr.released_end[0] <= a0  # at its doorstep too, still waiting


def test_the_second_robot_goes_first_only_while_the_first_is_beyond_the_margin(brute):
    adg = _crossing()
    orders = adg.passing_orders()
    p = int(np.flatnonzero(orders.bidirectional)[0])
    a0, a1 = orders.pair_arrive[p].tolist()
    away = a0 - int(adg.offsets[0])  # robot 0's actions before its arrival, at the start
    for margin, state in ((away - 1, PairState.REVERSED), (away, PairState.OPEN)):
        tr = orders.with_states(True, (0, 0, margin)).tracker()
        assert tr.orders.lookahead[3] == margin
        tr.deliver(np.arange(adg.offsets[1], a1))  # robot 1 at its doorstep
        assert tr.pair_state[p] == state, margin
    assert tr.released_end[1] <= a1  # robot 0 is too near: robot 1 waits for it
    tr.deliver(np.arange(adg.offsets[0], a0))
    assert tr.pair_state[p] == PairState.FORWARD and tr.released_end[0] > a0
    brute.run_to_end(adg, tr)  # and nobody deadlocks


def test_both_ready_in_one_batch_only_one_is_released_into_the_location():
    adg = _crossing()
    orders = adg.passing_orders()
    p = int(np.flatnonzero(orders.bidirectional)[0])
    a0, a1 = orders.pair_arrive[p].tolist()
    tr = orders.with_states(True, (0, 0)).tracker()
    both = np.r_[np.arange(adg.offsets[0], a0), np.arange(adg.offsets[1], a1)]
    tr.deliver(both)  # one compiled pass: both robots become ready in it
    released = [tr.released_end[0] > a0, tr.released_end[1] > a1]
    assert sum(released) == 1
    assert tr.pair_state[p] == (PairState.FORWARD if released[0] else PairState.REVERSED)


@pytest.fixture(scope="module")
def small(brute, shared):
    """ADG and passing orders of a 20-robot third-party plan."""
    plan, inst = brute.load_smart(shared, "empty-32-32-random-1-20.paths.txt")
    adg = build_adg(plan, inst)
    return adg, adg.passing_orders()


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(ops=st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 6)), min_size=1, max_size=40))
def test_legal_switches_keep_the_graph_acyclic_and_each_robots_order(small, brute, ops):
    """Any sequence of legal switches (interleaved with deliveries) stays safe."""
    adg, orders = small
    tr = orders.tracker()
    for pick, batch in ops:
        p = pick % orders.num_pairs
        legal = tr.can_flip(p)
        if not tr.settled(p):  # the incremental check equals a full rebuild's answer
            trial = tr.edge_flags()
            first = int(tr.pair_state[p])
            trial[orders.pair_edge[p, first]], trial[orders.pair_edge[p, 1 - first]] = False, True
            assert legal == nx.is_directed_acyclic_graph(brute.graph(adg, orders, trial))
        assert tr.flip(p) == legal
        assert nx.is_directed_acyclic_graph(brute.graph(adg, orders, tr.edge_flags()))
        nxt = adg.offsets[:-1] + tr.next_action
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        tr.deliver(nxt[ready[:batch]])
    brute.run_to_end(adg, tr)  # never a deadlock
    delivered = tr.delivered  # every robot's own order: a prefix was released at each step
    assert delivered.all() and (tr.next_action == np.diff(adg.offsets)).all()


def test_flip_is_refused_once_settled_and_open_pairs_cannot_flip(small):
    adg, orders = small
    tr = orders.with_states(True).tracker()
    opened = np.flatnonzero(tr.pair_state == PairState.OPEN)
    assert len(opened) and not tr.can_flip(int(opened[0]))
    tr = orders.tracker()
    while not tr.done:
        nxt = adg.offsets[:-1] + tr.next_action
        tr.deliver(nxt[tr.frontier > tr.next_action])
    assert not any(tr.can_flip(p) for p in range(orders.num_pairs))
