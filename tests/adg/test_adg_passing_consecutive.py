"""The ``"consecutive"`` passing structure: every consecutive visit pair switchable, safely."""

from __future__ import annotations

from collections import defaultdict

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import build_adg
from mapf_gym.adg.passing import passing_orders
from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan


def visits(adg) -> dict[int, list[tuple[int, int, int]]]:
    """Per location, the ``(robot, arrival, departure)`` of every visit (-1: start / goal)."""
    out = defaultdict(list)
    for r in range(adg.num_robots):
        moves = [a for a in range(adg.offsets[r], adg.offsets[r + 1])
                 if adg.start_loc[a] != adg.end_loc[a]]  # fmt: skip
        for i, a in enumerate(moves):
            out[int(adg.start_loc[a])].append((r, moves[i - 1] if i else -1, a))
        if moves:
            out[int(adg.end_loc[moves[-1]])].append((r, moves[-1], -1))
    return out


def unordered_visits(adg, graph: nx.DiGraph) -> list[tuple[int, tuple, tuple]]:
    """Visits of one location by two robots that the dependencies leave unordered.

    Two visits ``u``, ``w`` are ordered when ``u``'s departure reaches ``w``'s arrival (or
    the other way round); a start visit (no arrival) can only come first, a goal visit (no
    departure) only last.
    """
    reach = {}
    for g in nx.topological_sort(graph):  # bitsets of the actions each one reaches
        reach[g] = 0
    for g in reversed(list(nx.topological_sort(graph))):
        acc = 1 << g
        for s in graph.successors(g):
            acc |= reach[s]
        reach[g] = acc

    def before(u, w):
        return u[2] >= 0 and w[1] >= 0 and (reach[u[2]] >> w[1]) & 1

    bad = []
    for loc, vs in visits(adg).items():
        for i, u in enumerate(vs):
            for w in vs[i + 1 :]:
                if u[0] != w[0] and not (before(u, w) or before(w, u)):
                    bad.append((loc, u, w))
    return bad


def _three_through_one_cell():
    """Robots 0, 1, 2 pass the centre (2, 2) one after the other (two consecutive pairs).

    Robot 0 drives east along row 2, robot 1 south along column 2 (after a step west, so
    that it is not released into (2, 1) at once), robot 2 follows robot 1
    from (1, 1) through (2, 1) and the centre to its goal (3, 2).
    """
    grid = GridMap.from_ascii("\n".join(["....."] * 5))
    paths = [
        [(0, 2), (1, 2), (2, 2), (3, 2), (4, 2)],
        [(3, 0), (2, 0), (2, 0), (2, 1), (2, 2), (2, 3), (2, 4)],
        [(1, 1)] * 5 + [(2, 1), (2, 2), (3, 2)],
    ]
    inst = Instance(grid, [p[0] for p in paths], [p[-1] for p in paths], [1, 2, 3])
    return build_adg(Plan.from_cell_paths(paths), inst)


def test_every_consecutive_visit_pair_is_switchable_but_never_two_sharing_a_visit(brute):
    adg = _three_through_one_cell()
    centre = 2 * 5 + 2  # (2, 2)
    iso, fine = adg.passing_orders(), adg.passing_orders("consecutive")
    assert fine.structure == "consecutive" and adg.passing_orders("consecutive") is fine
    assert (iso.pair_loc == centre).sum() == 1  # isolated: one visit apart
    ab, bc = np.flatnonzero(fine.pair_loc == centre)
    assert fine.pair_arrive[ab, 1] == fine.pair_arrive[bc, 0]  # they share robot 1's visit
    shared = fine.pair_arrive[ab, 1]
    assert {int(fine.gate[shared]), int(fine.gate_alt[shared])} == {ab, bc}
    assert not (fine.bidirectional[ab] and fine.bidirectional[bc])
    tr = fine.with_states(False, hold=0).tracker()  # nobody released into the centre yet
    assert tr.can_flip(ab) and not tr.can_flip(bc)  # robot 2 cannot overtake at one cell
    behind = tr.group_of(1, 2)  # robot 2 follows robot 1 from (2, 1), midpoints included
    assert bc in behind and len(behind) == 3
    assert tr.flip_group(behind)  # but along the stretch: robot 2, then 1 (0 first)
    assert not tr.can_flip(ab)  # then robot 1 before robot 0 would close a cycle
    assert tr.flip_group(behind) and tr.flip(ab)  # the other way round
    assert not tr.flip_group(tr.group_of(1, 2))  # robot 2 before 1 before 0 before 2
    brute.run_to_end(adg, tr)  # robot 1 passes first, then 0, then 2: no deadlock
    with pytest.raises(ConfigError, match="structure must be one of isolated, consecutive"):
        adg.passing_orders("nope")
    assert np.array_equal(  # the ADG passes its isolated marks: the same as a fresh build
        passing_orders(adg, structure="consecutive").bidirectional, fine.bidirectional
    )
    for bad in (np.array([1, 2]), np.zeros((2, 3), dtype=int), np.zeros((1, 2))):
        with pytest.raises(ConfigError, match=r"candidates must be integer \[k, 2\]"):
            passing_orders(adg, structure="consecutive", candidates=bad)


@pytest.mark.parametrize("structure", ["isolated", "consecutive"])
def test_marked_pairs_are_disjoint_acyclic_and_keep_every_visit_ordered(brute, shared, structure):
    """Any orientation of the bidirectional pairs (sampled) is acyclic and orders every visit."""
    plan, inst = brute.load_smart(shared, "empty-32-32-random-1-50.paths.txt")
    adg = build_adg(plan, inst)
    orders = adg.passing_orders(structure)
    marked = np.flatnonzero(orders.bidirectional)
    assert len(marked) > 0
    arrivals = orders.pair_arrive[marked].ravel()
    assert len(np.unique(arrivals)) == len(arrivals)  # open pairs never share a visit
    assert (orders.gate[arrivals] == np.repeat(marked, 2)).all()  # and gate their arrivals
    rng = np.random.default_rng(0)
    for _ in range(10):
        on = orders.edge_on.copy()
        rev = marked[rng.random(len(marked)) < 0.5]
        on[orders.pair_edge[rev, 0]] = False
        on[orders.pair_edge[rev, 1]] = True
        graph = brute.graph(adg, orders, on)
        assert nx.is_directed_acyclic_graph(graph)
        assert not unordered_visits(adg, graph)


@pytest.fixture(scope="module")
def fine(brute, shared):
    """ADG and consecutive passing orders of a 20-robot third-party plan."""
    plan, inst = brute.load_smart(shared, "empty-32-32-random-1-20.paths.txt")
    adg = build_adg(plan, inst)
    orders = adg.passing_orders("consecutive")
    assert orders.num_pairs > adg.passing_orders().num_pairs
    return adg, orders


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(ops=st.lists(st.tuples(st.integers(0, 10**6), st.integers(1, 6)), min_size=1, max_size=40))
def test_legal_switches_keep_every_visit_ordered_and_equal_a_rebuild(fine, brute, ops):
    """Legal switches (with deliveries) stay acyclic, ordered, deadlock free, as a rebuild says.

    Half of the time a pair is drawn among the switchable ones sharing a visit with another
    pair, where a wrong check would let two robots into one location; a third of the time
    its whole group (every unsettled pair of its two robots) flips at once. The orders the
    run ended with are checked against a rebuild: acyclic, every visit ordered.
    """
    adg, orders = fine
    tr = orders.with_states(False, hold=2).tracker()  # held releases: more stay switchable
    shared = orders.gate_alt[orders.pair_arrive].max(axis=1) >= 0
    for pick, batch in ops:
        cands = np.flatnonzero(tr.switchable(in_window=False) & shared)
        p = int(cands[pick % len(cands)] if pick % 2 and len(cands) else pick % orders.num_pairs)
        first = int(tr.pair_state[p])
        robots = orders.robot[orders.pair_arrive[p]]
        group = tr.group_of(robots[first], robots[1 - first]) if pick % 3 == 0 else [p]
        if len(group) and all(not tr.settled(q) for q in group):  # as a full rebuild says
            trial, side = tr.edge_flags(), tr.pair_state[group].astype(np.int64)
            trial[orders.pair_edge[group, side]], trial[orders.pair_edge[group, 1 - side]] = 0, 1
            legal = nx.is_directed_acyclic_graph(brute.graph(adg, orders, trial))
            assert (tr.flip_group(group) if pick % 3 == 0 else tr.flip(p)) == legal
        else:
            assert not tr.can_flip(p) and not tr.flip(p)
        nxt = adg.offsets[:-1] + tr.next_action
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        tr.deliver(nxt[ready[:batch]])
    brute.run_to_end(adg, tr)  # never a deadlock
    assert (tr.next_action == np.diff(adg.offsets)).all()  # every robot's own order
    graph = brute.graph(adg, orders, tr.edge_flags())
    assert nx.is_directed_acyclic_graph(graph) and not unordered_visits(adg, graph)
