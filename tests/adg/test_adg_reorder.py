"""Re-optimising passing orders: group flips, held releases, the greedy pass and the search."""

from __future__ import annotations

import graphlib
import itertools

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import PairState, build_adg
from mapf_gym.adg.features import nominal_durations
from mapf_gym.adg.reorder import (
    Buffers,
    Forecast,
    candidate_groups,
    greedy_orders,
    search_orders,
)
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


def _with_holes(adg, tr, rng):
    """Deliver some released actions ahead of their robot's next one (as latency does)."""
    nxt = adg.offsets[:-1] + tr.next_action
    ahead = np.flatnonzero(tr.frontier > tr.next_action + 1)
    picks = ahead[rng.random(len(ahead)) < 0.5]
    if len(picks):
        tr.deliver(nxt[picks] + 1)


def _reference(adg, tr, now, delay, duration, flags):
    """Window finish times and their sum by a topological sort in Python (None: a cycle)."""
    o, robot = tr.orders, adg.robot
    first, limit = adg.offsets[:-1] + tr.next_action, tr.window_end()
    inside = {u for a, b in zip(first, limit) for u in range(a, b) if not tr.delivered[u]}
    preds = {u: [u - 1] if u - 1 in inside and u > first[robot[u]] else [] for u in inside}
    for u in inside:
        edges = o.in_pos[o.in_ptr[u] : o.in_ptr[u + 1]]
        preds[u] += [int(o.edge_src[e]) for e in edges if flags[e] and o.edge_src[e] in inside]
    try:
        order = list(graphlib.TopologicalSorter(preds).static_order())
    except graphlib.CycleError:
        return None, np.inf
    fin = {}
    for u in order:
        start = now + delay[robot[u]] if u == first[robot[u]] else now
        fin[u] = max([start] + [fin[p] for p in preds[u]]) + duration[u]
    ends = [b - 1 for b in limit]
    return fin, sum(fin[e] if e in inside and e >= a else now for a, e in zip(first, ends))


@pytest.mark.parametrize("seed", range(8))
def test_prediction_equals_a_reference_and_its_gains_a_window_scan(small, seed):
    """The compiled prediction (chain walks) is exact, holes and cycles included; the gains
    it derives equal a scan of the window and ignore finish times beyond it."""
    adg, orders, duration = small
    rng = np.random.default_rng(seed)
    tr, delay = _midway(adg, orders, seed, rounds=5 + 3 * seed)
    _with_holes(adg, tr, rng)
    flags = tr.prediction_flags()
    if seed % 2:  # random directions on: cycles are possible
        flags[orders.pair_edge[rng.random(orders.num_pairs) < 0.2].ravel()] = True
    finish, gains = np.full(len(duration), np.nan), np.full(orders.num_pairs, 7.0)
    total = tr.predict(2.0, delay, duration, edge_on=flags, finish=finish, gains=gains)
    fin, expect = _reference(adg, tr, 2.0, delay, duration, flags)
    if fin is None:
        assert total == np.inf
        return
    assert total == pytest.approx(expect)
    window = np.array(sorted(fin))
    assert finish[window].tolist() == [fin[u] for u in window.tolist()]
    scan = tr.flip_gains(2.0, delay, duration, finish, edge_on=flags)
    assert gains.tobytes() == scan.tobytes()
    assert tr.last_gainers.tolist() == np.flatnonzero(np.isfinite(scan)).tolist()
    stale = finish.copy()
    outside = np.ones(len(duration), dtype=bool)
    outside[window] = False
    stale[outside] = rng.uniform(-1e3, 1e3, int(outside.sum()))
    assert tr.flip_gains(2.0, delay, duration, stale, edge_on=flags).tobytes() == scan.tobytes()


def test_group_checks_in_one_call_equal_checks_one_by_one(small):
    """Group cycle checks flip the flags in place and restore them; the candidate kernel
    returns exactly the groups that pass, in order."""
    adg, orders, _ = small
    for seed in range(6):
        tr, _ = _midway(adg, orders, seed, rounds=10)
        rng = np.random.default_rng(seed)
        pool = np.flatnonzero(tr.switchable(in_window=False))
        r = orders.robot[orders.pair_arrive[pool]]
        first = np.where(tr.pair_state[pool] == PairState.FORWARD, r[:, 0], r[:, 1])
        second = r[:, 0] + r[:, 1] - first
        picks = rng.permutation(len(pool))[:15]
        flags, before = tr.edge_flags(), tr.edge_flags()
        expect = []
        for i in picks.tolist():
            group = tr.group_of(int(first[i]), int(second[i]))
            trial = flags.copy()
            state = tr.pair_state[group].astype(np.int64)
            trial[orders.pair_edge[group, state]] = False
            trial[orders.pair_edge[group, 1 - state]] = True
            back = orders.planned_time[orders.pair_depart[group[state == 0], 1]]
            bound = float(back.max()) if len(back) else -np.inf
            one_by_one = any(tr.closes_cycle(int(p), trial, bound, 2000) for p in group)
            assert tr.group_closes_cycle(group, flags, budget=2000) == one_by_one
            assert flags.tobytes() == before.tobytes()
            if not one_by_one:
                expect.append(group.tolist())
        got = tr.flippable_groups(first[picks], second[picks], 100, 2000)
        assert [g.tolist() for g in got] == expect
        assert [g.tolist() for g in tr.flippable_groups(first[picks], second[picks], 2, 2000)] == (
            expect[:2]
        )


def test_round_buffers_change_nothing(small):
    """A search predicting into reused buffers returns what one allocating does."""
    adg, orders, duration = small
    buffers = None
    for seed in range(12):
        tr, delay = _midway(adg, orders, seed, rounds=10 + seed)
        buffers = Buffers.of(tr) if buffers is None else buffers
        plain = search_orders(tr, Forecast(0.5, delay, duration))
        reused = search_orders(tr, Forecast(0.5, delay, duration, buffers))
        assert plain.objective == reused.objective and plain.nodes == reused.nodes
        assert [g.tolist() for g in plain.groups] == [g.tolist() for g in reused.groups]
