"""Property tests on random (often invalid) plans: the dense count is exact, kept edges are
dense pairs, and a cycle is reported exactly when the dense ADG has one."""

from __future__ import annotations

import networkx as nx
import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.adg import build_adg
from mapf_gym.errors import ADGCycleError, InvalidPlanError
from mapf_gym.maps import GridMap, Instance
from mapf_gym.plan import Plan, RobotPath

GRID = GridMap.from_ascii("...\n...\n...")
STEPS = [(0, 0), (0, -1), (1, 0), (0, 1), (-1, 0)]


@st.composite
def random_plans(draw):
    n = draw(st.integers(1, 4))
    starts = draw(st.lists(st.sampled_from(range(9)), min_size=n, max_size=n, unique=True))
    model = draw(st.sampled_from(["standard", "rotation", "kinodynamic"]))
    heads = draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))
    paths = []
    for s, h in zip(starts, heads):
        x, y = s % 3, s // 3
        cells, times, hs, t = [(x, y)], [0.0], [h], 0.0
        for _ in range(draw(st.integers(0, 6))):
            step = draw(st.sampled_from(range(5)))
            dx, dy = STEPS[step]
            if 0 <= x + dx < 3 and 0 <= y + dy < 3 and step:
                x, y, h = x + dx, y + dy, step - 1  # drive forward
            elif model != "standard":
                h = draw(st.integers(0, 3))  # wait or turn in place
            t += draw(st.sampled_from([0.5, 1.0, 2.25])) if model == "kinodynamic" else 1.0
            cells.append((x, y))
            times.append(t)
            hs.append(h)
        paths.append(RobotPath(cells, times, None if model == "standard" else hs))
    split = draw(st.booleans())
    plan = Plan(tuple(paths), model=model)
    return plan, [p.cells[0].tolist() for p in paths], heads, split


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_plans())
def test_random_plans(brute, case):
    plan, starts, heads, split = case
    goals = [p.cells[-1].tolist() for p in plan.paths]
    if len({tuple(g) for g in goals}) < len(goals):
        return  # the instance needs distinct goals
    inst = Instance(GRID, starts, goals, heads)
    try:
        adg = build_adg(plan, inst, split_moves=split)
    except InvalidPlanError:
        return  # someone is planned onto a finished robot's cell
    except ADGCycleError as exc:
        # rebuild the dense graph by brute force from the same actions, without the check
        g = _dense_graph(plan, inst, split)
        assert not nx.is_directed_acyclic_graph(g)
        cycle_nodes = set(exc.actions)
        assert len(cycle_nodes) >= 2
        return
    dense = brute.dense_pairs(adg)
    assert len(dense) == adg.num_type2_dense
    assert set(zip(adg.type2_src.tolist(), adg.type2_dst.tolist())) <= dense
    g = nx.DiGraph(list(dense))
    g.add_nodes_from(range(adg.num_actions))
    g.add_edges_from((k, k + 1) for k in np.flatnonzero(np.diff(adg.robot) == 0).tolist())
    assert nx.is_directed_acyclic_graph(g)


def _dense_graph(plan, inst, split):
    """The dense ADG of a plan whose build raised a cycle (actions rebuilt directly)."""
    from mapf_gym.adg.actions import plan_actions

    acts = plan_actions(plan, inst, split_moves=split)
    g = nx.DiGraph()
    g.add_nodes_from(range(len(acts.robot)))
    g.add_edges_from((k, k + 1) for k in np.flatnonzero(np.diff(acts.robot) == 0).tolist())
    for p in range(len(acts.robot)):
        for q in range(len(acts.robot)):
            if (
                acts.robot[p] != acts.robot[q]
                and acts.start_loc[p] == acts.end_loc[q]
                and acts.planned_time[p] <= acts.planned_time[q]
            ):
                g.add_edge(p, q)
    return g
