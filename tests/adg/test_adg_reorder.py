"""Re-optimising passing orders: group flips, held releases, the greedy pass and the search."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import PairState, build_adg
from mapf_gym.adg.features import nominal_durations
from mapf_gym.adg.reorder import Forecast, candidate_groups, greedy_orders, search_orders
from mapf_gym.robot import RobotModel


@pytest.fixture(scope="module")
def small(brute, shared):
    """ADG, passing orders and nominal durations (s) of a 20-robot third-party plan."""
    plan, inst = brute.load_smart(shared, "empty-32-32-random-1-20.paths.txt")
    adg = build_adg(plan, inst)
    return adg, adg.passing_orders(), np.ascontiguousarray(nominal_durations(adg, RobotModel()))


def _midway(adg, orders, seed, hold=3, rounds=None):
    """A tracker part-way through execution (random batches of deliveries) and a forecast."""
    rng = np.random.default_rng(seed)
    tr = orders.with_states(True, (3, 0), hold).tracker()
    for _ in range(int(rng.integers(0, 30)) if rounds is None else rounds):
        nxt = adg.offsets[:-1] + tr.next_action
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        if len(ready) == 0:
            break
        tr.deliver(nxt[rng.permutation(ready)[: int(rng.integers(1, 8))]])
    delay = np.where(rng.random(adg.num_robots) < 0.3, rng.uniform(1.0, 8.0, adg.num_robots), 0.0)
    return tr, delay


def _acyclic(brute, adg, orders, tr):
    flags = tr.prediction_flags()  # open pairs aside: any orientation of theirs is acyclic
    return nx.is_directed_acyclic_graph(brute.graph(adg, orders, flags))


def test_held_release_waits_until_the_robot_is_near(small):
    adg, orders, _ = small
    tr = orders.with_states(False, (3, 0), 2).tracker()
    plain = orders.with_states(False).tracker()
    held = tr.frontier < plain.frontier
    assert held.any()  # some first arrivals are held back at the start
    r = int(np.flatnonzero(held)[0])
    g = adg.offsets[r] + tr.frontier[r]  # the held arrival
    p = orders.gate[g]
    assert p >= 0 and orders.pair_arrive[p, 0] == g and not tr.settled(p)
    while adg.offsets[r] + tr.next_action[r] < g - 2:  # the robot approaches
        assert tr.frontier[r] == g - adg.offsets[r]
        tr.deliver(np.array([adg.offsets[r] + tr.next_action[r]]))
    assert tr.frontier[r] > g - adg.offsets[r] or tr.pending[g] > 0


def test_group_flip_of_a_crossing_stretch(brute, small):
    """Pairs between two robots are flipped together; a lone flip of one may be refused."""
    adg, orders, _ = small
    tr = orders.with_states(False, (3, 0), 10**6).tracker()  # nothing settles early
    pool = np.flatnonzero(tr.switchable(in_window=False))
    robots = orders.robot[orders.pair_arrive[pool]]
    key = robots[:, 0] * adg.num_robots + robots[:, 1]
    flipped = 0
    for k in np.unique(key):
        group = pool[key == k]
        legal = not tr.group_closes_cycle(group, tr.edge_flags())
        trial = tr.edge_flags()
        trial[orders.pair_edge[group, 0]] = False
        trial[orders.pair_edge[group, 1]] = True
        assert legal == nx.is_directed_acyclic_graph(brute.graph(adg, orders, trial))
        assert tr.flip_group(group) == legal
        flipped += legal
        assert nx.is_directed_acyclic_graph(brute.graph(adg, orders, tr.edge_flags()))
    assert flipped > 0
    assert not tr.flip_group(np.array([], dtype=np.int64))
    assert (tr.pair_state[pool] <= PairState.REVERSED).all()


def test_group_flip_refuses_mixed_robots(small):
    adg, orders, _ = small
    tr = orders.tracker()
    pool = np.flatnonzero(tr.switchable(in_window=False))
    first = orders.robot[orders.pair_arrive[pool, 0]]
    mixed = pool[[0, int(np.flatnonzero(first != first[0])[0])]]
    assert not tr.flip_group(mixed)
    assert (tr.pair_state == PairState.FORWARD).all()


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 10**6))
def test_search_is_acyclic_and_never_worse_than_the_greedy(brute, small, seed):
    adg, orders, duration = small
    tr, delay = _midway(adg, orders, seed)
    fc = Forecast(0.0, delay, duration)
    greedy = greedy_orders(tr, fc)
    best = search_orders(tr, fc)
    assert best.objective <= greedy.objective + 1e-9 <= best.baseline + 1e-9
    for group in best.groups:
        assert tr.flip_group(group)
    assert _acyclic(brute, adg, orders, tr)
    value = tr.predict(0.0, delay, duration, edge_on=tr.prediction_flags())
    assert value == pytest.approx(best.objective)


def test_search_is_exact_on_small_candidate_sets(small):
    """With nodes to spare, the search matches brute force over its candidate groups."""
    adg, orders, duration = small
    searched = improved = 0
    for seed in range(60):
        tr, delay = _midway(adg, orders, seed, rounds=10 + seed % 20)
        fc = Forecast(0.0, delay, duration)
        flags = tr.prediction_flags()
        finish = np.empty(len(duration))
        base = tr.predict(0.0, delay, duration, edge_on=flags, finish=finish)
        gains = tr.flip_gains(0.0, delay, duration, finish, edge_on=flags)
        groups = candidate_groups(tr, gains, 6)
        if not groups:
            continue
        searched += 1
        brute = min(_brute_values(tr, fc, groups), default=base)
        best = search_orders(tr, fc, max_groups=6, max_nodes=10**4)
        assert best.objective >= brute - 1e-9  # never claims better than attainable
        assert best.objective <= min(brute, greedy_orders(tr, fc).objective) + 1e-9
        improved += best.objective < base - 1e-9
    assert searched > 0 and improved > 0


def _brute_values(tr, fc, groups):
    """Predicted objective of every acyclic subset of ``groups`` flipped."""
    for picks in itertools.product((0, 1), repeat=len(groups)):
        chosen = [g for g, pick in zip(groups, picks) if pick]
        trial = tr.copy()
        if all(trial.flip_group(g) for g in chosen):
            flags = trial.prediction_flags()
            yield trial.predict(fc.now, fc.start_delay, fc.duration, edge_on=flags)


@settings(
    max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(seed=st.integers(0, 10**6))
def test_incremental_prediction_equals_a_full_one(small, seed):
    """Adding pair directions to a relaxed prediction: the pushed delays equal a rebuild."""
    adg, orders, duration = small
    tr, delay = _midway(adg, orders, seed)
    rng = np.random.default_rng(seed)
    pairs = np.flatnonzero(tr.switchable())
    if len(pairs) == 0:
        return
    flags = tr.prediction_flags()
    flags[orders.pair_edge[pairs].ravel()] = False  # all relaxed
    base = np.empty(len(duration))
    value = tr.predict(1.0, delay, duration, edge_on=flags, finish=base)
    side = rng.integers(0, 2, len(pairs))
    keep = rng.random(len(pairs)) < 0.7
    edges = orders.pair_edge[pairs[keep], side[keep]]
    finish = base.copy()
    delta = tr.raise_prediction(base, finish, duration, edges, flags, 10**5)
    full = flags.copy()
    full[edges] = True
    expect = np.empty(len(duration))
    total = tr.predict(1.0, delay, duration, edge_on=full, finish=expect)
    if not np.isfinite(total):
        assert not np.isfinite(delta)
        return
    assert value + delta == pytest.approx(total)
    window = np.concatenate(
        [np.arange(a, b) for a, b in zip(adg.offsets[:-1] + tr.next_action, tr.window_end())]
    )
    window = window[~tr.delivered[window]]
    np.testing.assert_allclose(finish[window], expect[window])
    finish[tr.last_touched] = base[tr.last_touched]
    assert finish.tobytes() == base.tobytes()
