"""Compiled (numba) cycle checks of flipping groups of pairs together (re-optimisation).

* :func:`group_reaches`: whether flipping a group of pairs together closes a cycle (one
  :func:`~mapf_gym.adg.passing_kernels.reaches` per pair, on the caller's flags flipped in
  place and restored);
* :func:`flippable_groups`: the groups of given robot pairs that flip acyclically.

Called by :class:`~mapf_gym.adg.switching.PassingTracker`; the predictions and gains of the
re-optimisation are in :mod:`mapf_gym.adg.reorder_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from mapf_gym.adg.passing_kernels import reaches


@njit(cache=True)
def group_reaches(
    pairs, pair_state, edge_on, max_back, budget, pair_arrive, pair_depart, pair_edge,
    planned_time, robot_of, ends, succ_ptr, succ, label, scanned_from, stack,
):  # fmt: skip  # pragma: no cover - compiled
    """Whether flipping the fixed ``pairs`` together under ``edge_on`` closes a cycle.

    The pairs' directions are flipped in ``edge_on`` (restored before returning); then,
    for each pair, whether its first robot's arrival reaches its second robot's departure
    (:func:`~mapf_gym.adg.passing_kernels.reaches`, bound by that departure's planned time,
    ``max_back`` and the latest planned departure of the pairs flipped back against the
    plan). ``budget`` is per pair; a pair not fixed counts as a cycle. The other arguments
    are the tracker's graph arrays and the scratch of ``reaches``.
    """
    k = len(pairs)
    for i in range(k):
        if pair_state[pairs[i]] > 1:
            return True
    saved = np.empty((k, 2), dtype=np.bool_)
    for i in range(k):
        p = pairs[i]
        f = pair_state[p]
        saved[i, 0], saved[i, 1] = edge_on[pair_edge[p, f]], edge_on[pair_edge[p, 1 - f]]
        if f == 0:  # the flip adds a dependency going back in planned time
            max_back = max(max_back, planned_time[pair_depart[p, 1]])
    for i in range(k):
        edge_on[pair_edge[pairs[i], pair_state[pairs[i]]]] = False
    for i in range(k):
        edge_on[pair_edge[pairs[i], 1 - pair_state[pairs[i]]]] = True
    found = False
    for i in range(k):
        p = pairs[i]
        f = pair_state[p]
        a_first, d_second = pair_arrive[p, f], pair_depart[p, 1 - f]
        bound = max(planned_time[d_second], max_back)
        if reaches(
            a_first, d_second, pair_edge[p, f], bound, budget, robot_of, ends, planned_time,
            succ_ptr, succ, edge_on, label, scanned_from, stack,
        ):  # fmt: skip
            found = True
            break
    for i in range(k - 1, -1, -1):  # restore, last change first
        p = pairs[i]
        f = pair_state[p]
        edge_on[pair_edge[p, 1 - f]] = saved[i, 1]
        edge_on[pair_edge[p, f]] = saved[i, 0]
    return found


@njit(cache=True)
def flippable_groups(
    firsts, seconds, limit, keys, order, num_robots, pair_state, pair_arrive, front, delivered,
    max_back, budget, pair_depart, pair_edge, planned_time, robot_of, ends, succ_ptr, succ,
    edge_on, label, scanned_from, stack,
):  # fmt: skip  # pragma: no cover - compiled
    """The groups of robot ``firsts[i]`` passing before ``seconds[i]`` that flip acyclically.

    A group is every fixed, unsettled pair between the two robots in that order, by
    ascending id (``keys`` / ``order``: the pair ids sorted by their two robots' key
    ``min * num_robots + max``). They are taken in the order given and each is checked with
    :func:`group_reaches` (on ``edge_on``, restored); at most ``limit`` of those that pass
    are returned. The other arguments are the tracker's arrays and the scratch of
    :func:`~mapf_gym.adg.passing_kernels.reaches`.

    Returns:
        ``(ptr, ids)``: group ``g`` is ``ids[ptr[g]:ptr[g + 1]]``.
    """
    los = np.empty(len(firsts), dtype=np.int64)
    his = np.empty(len(firsts), dtype=np.int64)
    size = 0
    for i in range(len(firsts)):
        a, b = firsts[i], seconds[i]
        k = min(a, b) * num_robots + max(a, b)
        los[i] = np.searchsorted(keys, k, side="left")
        his[i] = np.searchsorted(keys, k, side="right")
        size += his[i] - los[i]
    ids = np.empty(size, dtype=np.int64)
    ptr = np.zeros(len(firsts) + 1, dtype=np.int64)
    m = g = 0
    for i in range(len(firsts)):
        if g == limit:
            break
        start = m
        for j in range(los[i], his[i]):
            p = order[j]
            s = pair_state[p]
            if s > 1:
                continue  # open
            a_first = pair_arrive[p, s]
            if a_first < front[robot_of[a_first]] or delivered[a_first]:
                continue  # settled
            if robot_of[a_first] == firsts[i]:
                ids[m] = p
                m += 1
        if group_reaches(
            ids[start:m], pair_state, edge_on, max_back, budget, pair_arrive, pair_depart,
            pair_edge, planned_time, robot_of, ends, succ_ptr, succ, label, scanned_from, stack,
        ):  # fmt: skip
            m = start  # refused: it closes a cycle
            continue
        g += 1
        ptr[g] = m
    return ptr[: g + 1], ids[:m]
