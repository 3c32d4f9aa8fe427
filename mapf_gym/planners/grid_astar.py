"""The space-time A* kernel of :class:`~mapf_gym.planners.search.GridSolver` (numba).

An exact A* over ``(state, time)`` with unit-cost actions (so ``g`` is the time), where the
state is a cell (standard model) or ``cell * 4 + heading`` (rotation model). It reads the
arrays of a :class:`~mapf_gym.planners.constraints.ConstraintTable` (hard occupancy, edges,
parks, and the soft conflict-avoidance entries). Among least-arrival paths it prefers fewer
soft conflicts, then larger ``g`` on ties. After ``t_static`` nothing changes, so time is
collapsed there (each state keeps its best ``g`` then), which makes the search terminate.
The safe-interval alternative reading the same table is :mod:`~mapf_gym.planners.grid_sipp`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.planners.heap import heap_pop, heap_push
from mapf_gym.planners.stop import POLL_MASK, stop_requested


@nb.njit(cache=True)
def astar_kernel(
    start, goal, nh, nbr, hdist, occ, edge, park, socc, sedge, spark, use_soft,
    t_static, goal_last, budget, mark, bestc, sbestg, gen, start_owner, agent, k, max_g,
    deadline,
):  # fmt: skip
    """Space-time A*. Returns (code, states, expanded); code 0 found, 1 infeasible, 2 budget.

    Code 2 also when :func:`~mapf_gym.planners.stop.stop_requested` (Ctrl-C, or the clock at
    ``deadline`` ns), polled every 1024 expansions.

    Nodes whose ``f = g + h`` exceeds ``max_g`` are never generated (code 1 then means no
    path arriving by ``max_g``).
    """
    nst = nbr.shape[0] * nh
    t_occ = occ.shape[0]
    t_soft = socc.shape[0]
    seen = 2 * gen
    closed = 2 * gen + 1
    cap = 1 << 12
    n_state = np.empty(cap, np.int64)
    n_g = np.empty(cap, np.int64)
    n_conf = np.empty(cap, np.int64)
    n_par = np.empty(cap, np.int64)
    hkey = np.empty(cap, np.int64)
    hnode = np.empty(cap, np.int64)
    empty_path = np.empty(0, np.int64)
    c0 = start // nh
    if park[c0] <= 0 or (t_occ > 0 and occ[0, c0] > 0):
        return 1, empty_path, 0
    n_state[0] = start
    n_g[0] = 0
    n_conf[0] = 0
    n_par[0] = -1
    n_nodes = 1
    h0 = max(hdist[start], goal_last + 1)
    if h0 > max_g:
        return 1, empty_path, 0
    heap_push(hkey, hnode, 0, (h0 << 42) | ((1 << 21) - 1), 0)
    size = 1
    expanded = 0
    succ_s = np.empty(5, np.int64)
    succ_d = np.empty(5, np.int64)
    while size > 0:
        n = heap_pop(hkey, hnode, size)
        size -= 1
        s = n_state[n]
        g = n_g[n]
        layer = g if g < t_static else t_static
        idx = layer * nst + s
        if mark[idx] == closed:
            continue
        mark[idx] = closed
        expanded += 1
        if expanded > budget or ((expanded & POLL_MASK) == 0 and stop_requested(deadline)):
            return 2, empty_path, expanded
        c = s // nh
        if c == goal and g > goal_last:
            out = np.empty(g + 1, np.int64)
            m = n
            for i in range(g, -1, -1):
                out[i] = n_state[m]
                m = n_par[m]
            return 0, out, expanded
        # successors: (state, move direction or -1)
        ns = 0
        succ_s[ns] = s
        succ_d[ns] = -1
        ns += 1
        if nh == 1:
            for d in range(4):
                v = nbr[c, d]
                if v >= 0:
                    succ_s[ns] = v
                    succ_d[ns] = d
                    ns += 1
        else:
            h = s % 4
            succ_s[ns] = c * 4 + (h + 1) % 4
            succ_d[ns] = -1
            succ_s[ns + 1] = c * 4 + (h + 3) % 4
            succ_d[ns + 1] = -1
            ns += 2
            v = nbr[c, h]
            if v >= 0:
                succ_s[ns] = v * 4 + h
                succ_d[ns] = h
                ns += 1
        t1 = g + 1
        layer1 = t1 if t1 < t_static else t_static
        for j in range(ns):
            s2 = succ_s[j]
            d = succ_d[j]
            c2 = s2 // nh
            if t1 >= park[c2]:
                continue
            if t1 <= k and start_owner[c2] >= 0 and start_owner[c2] != agent:
                continue
            if t1 < t_occ and occ[t1, c2] > 0:
                continue
            if d >= 0 and g < t_occ and edge[g, c, d] > 0:
                continue
            h2 = hdist[s2]
            if h2 >= 1 << 30:
                continue
            idx2 = layer1 * nst + s2
            if mark[idx2] == closed:
                continue
            conf2 = n_conf[n]
            if use_soft:
                if t1 < t_soft:
                    conf2 += socc[t1, c2]
                    if d >= 0:
                        conf2 += sedge[g, c, d]
                if t1 >= spark[c2]:
                    conf2 += 1
                if conf2 > 32000:
                    conf2 = 32000
            if mark[idx2] == seen:
                if layer1 == t_static:
                    if sbestg[s2] < t1 or (sbestg[s2] == t1 and bestc[idx2] <= conf2):
                        continue
                elif bestc[idx2] <= conf2:
                    continue
            mark[idx2] = seen
            bestc[idx2] = conf2
            if layer1 == t_static:
                sbestg[s2] = t1
            hh = h2
            if goal_last + 1 - t1 > hh:
                hh = goal_last + 1 - t1
            if t1 + hh > max_g:
                continue
            if n_nodes == n_state.shape[0]:
                cap2 = 2 * n_nodes
                a = np.empty(cap2, np.int64)
                a[:n_nodes] = n_state
                n_state = a
                a = np.empty(cap2, np.int64)
                a[:n_nodes] = n_g
                n_g = a
                a = np.empty(cap2, np.int64)
                a[:n_nodes] = n_conf
                n_conf = a
                a = np.empty(cap2, np.int64)
                a[:n_nodes] = n_par
                n_par = a
            if size == hkey.shape[0]:
                a = np.empty(2 * size, np.int64)
                a[:size] = hkey
                hkey = a
                a = np.empty(2 * size, np.int64)
                a[:size] = hnode
                hnode = a
            n_state[n_nodes] = s2
            n_g[n_nodes] = t1
            n_conf[n_nodes] = conf2
            n_par[n_nodes] = n
            key = ((t1 + hh) << 42) | (conf2 << 21) | ((1 << 21) - 1 - t1)
            heap_push(hkey, hnode, size, key, n_nodes)
            size += 1
            n_nodes += 1
    return 1, empty_path, expanded
