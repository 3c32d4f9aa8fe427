"""Brute-force references for the ADG tests and a smart-plans loader."""

from __future__ import annotations

import re
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest


def dense_pairs(adg) -> set[tuple[int, int]]:
    """Every type-2 pair of the full rule, by brute force over each location."""
    deps = defaultdict(list)
    for p, (loc, r, t) in enumerate(
        zip(adg.start_loc.tolist(), adg.robot.tolist(), adg.planned_time.tolist())
    ):
        deps[loc].append((p, r, t))
    out = set()
    for q, (loc, r, t) in enumerate(
        zip(adg.end_loc.tolist(), adg.robot.tolist(), adg.planned_time.tolist())
    ):
        for p, rp, tp in deps.get(loc, ()):
            if rp != r and tp <= t:
                out.add((p, q))
    return out


def ancestors(adg) -> list[int]:
    """Per action, the bitset (Python int) of every action it transitively depends on."""
    preds = defaultdict(list)
    for s, d in zip(adg.type2_src.tolist(), adg.type2_dst.tolist()):
        preds[d].append(s)
    robot = adg.robot.tolist()
    anc = [0] * adg.num_actions
    for g in adg.topological_order().tolist():
        acc = 0
        ps = preds[g] + ([g - 1] if g > 0 and robot[g - 1] == robot[g] else [])
        for p in ps:
            acc |= anc[p] | (1 << p)
        anc[g] = acc
    return anc


def check_against_dense(adg) -> set[tuple[int, int]]:
    """Assert the kept edges are dense pairs and imply every dense pair; return the pairs."""
    dense = dense_pairs(adg)
    kept = set(zip(adg.type2_src.tolist(), adg.type2_dst.tolist()))
    assert kept <= dense
    assert len(dense) == adg.num_type2_dense
    order = adg.topological_order()
    pos = np.empty(adg.num_actions, dtype=np.int64)
    pos[order] = np.arange(adg.num_actions)
    assert np.all(pos[adg.type2_src] < pos[adg.type2_dst])
    anc = ancestors(adg)
    missing = [(p, q) for p, q in dense if not (anc[q] >> p) & 1]
    assert not missing, f"dense pairs not implied by the kept edges: {missing[:5]}"
    pairs = {(min(adg.robot[p], adg.robot[q]), max(adg.robot[p], adg.robot[q])) for p, q in dense}
    assert adg.features()["conflict_pairs"] == len(pairs)
    return dense


def load_smart(shared_dir: Path, name: str):
    """(plan, instance) of one smart-plans file."""
    from mapf_gym.maps import load_instance
    from mapf_gym.plan.io import read_plan

    m = re.match(r"(.+)-random-1-(\d+)\.paths\.txt", name)
    assert m, name
    mp, n = m.group(1), int(m.group(2))
    mv = shared_dir / "movingai"
    inst = load_instance(mv / "maps" / f"{mp}.map", mv / "scens" / f"{mp}-random-1.scen", n)
    return read_plan(shared_dir / "smart-plans" / name), inst


def dependency_graph(adg, orders, edge_on):
    """The networkx graph of ``orders`` under ``edge_on`` (type-1 chains, flagged entries)."""
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(range(adg.num_actions))
    same = np.flatnonzero(adg.robot[1:] == adg.robot[:-1])
    g.add_edges_from(zip(same.tolist(), (same + 1).tolist()))
    g.add_edges_from(zip(orders.edge_src[edge_on].tolist(), orders.type2_dst[edge_on].tolist()))
    return g


def run_to_end(adg, tr) -> None:
    """Deliver every robot's released next action, round after round, until all are done.

    Raises:
        AssertionError: nobody is released while actions are left (a deadlock).
    """
    while not tr.done:
        ready = np.flatnonzero(tr.frontier > tr.next_action)
        assert len(ready), "deadlock"
        tr.deliver(adg.offsets[ready] + tr.next_action[ready])


@pytest.fixture(scope="session")
def brute():
    """The brute-force helpers."""

    class _B:
        pass

    b = _B()
    b.dense_pairs = dense_pairs
    b.check = check_against_dense
    b.load_smart = load_smart
    b.graph = dependency_graph
    b.run_to_end = run_to_end
    return b
