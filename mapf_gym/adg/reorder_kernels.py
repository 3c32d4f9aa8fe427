"""Compiled (numba) kernels of the online re-optimisation (:mod:`mapf_gym.adg.reorder`).

* :func:`predict_finish`: predicted finish times of the actions in the receding window
  (longest paths); :func:`raise_finish` updates them incrementally when dependencies are
  added.
* :func:`pair_gains`: the local gain of reversing each pair inside the window.

The cycle checks of flipping groups of pairs are in :mod:`mapf_gym.adg.group_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _waits_on(u, b, p, pair_arrive, pair_depart, state):  # pragma: no cover - compiled
    """Whether ``u`` is the second arrival of fixed pair ``p`` (-1: none), bound by ``b``.

    ``b`` is the action whose finish set ``u``'s start: the first robot's departure.
    """
    if p < 0 or state[p] > 1:
        return False
    return pair_arrive[p, 1 - state[p]] == u and pair_depart[p, state[p]] == b


@njit(cache=True)
def predict_finish(
    now, start_delay, duration, delivered, robot_of, first, limit, succ_ptr, succ, succ_robot,
    edge_on, gate, gate_alt, pair_arrive, pair_depart, state, finish, waited, pend, live_ptr,
    bound_by, pos, chain, live_end, stack, live,
):  # fmt: skip  # pragma: no cover - compiled
    """Predicted finish time of the actions in a receding window (longest paths).

    The window of robot ``r`` is its actions ``first[r]:limit[r]`` (its first undelivered
    action on); dependencies from or to actions outside every window are ignored. Each
    robot's first undelivered action starts no earlier than ``now + start_delay[r]``; every
    action starts when its robot's previous action (if in the window) and its dependencies
    that are on have finished, and lasts ``duration`` (s). ``finish`` (float ``[A]``)
    receives the predicted finish times of the window's actions; the other arguments are
    the tracker's state and graph arrays (``succ_robot``: the robot of each successor).

    The dependencies inside the window are listed once (``live``); then each robot's chain
    is walked as far as they allow, and a robot stopped at an action is taken up again when
    the action's last dependency finishes (Kahn's order over the type-2 dependencies only).
    Until an action is done, ``finish`` holds the time its dependencies let it start.
    Scratch: ``pend`` (int, 1 + the dependencies not finished yet of each action in the
    window, 0 outside) and ``live_ptr`` (int) are ``[A]``, ``pend`` 0 on entry and on
    return (only the window's entries are touched, so a call costs O(window), not O(A));
    ``pos`` (int), ``chain`` (float), ``live_end`` (int) are ``[N]``, ``stack`` int
    ``[N + A]`` and ``live`` int ``[E]``, any contents. With a cycle, the finish times of
    the actions on or after it are left unspecified. ``waited`` (int ``[A]``) receives the
    second robots' arrivals (``gate`` and ``gate_alt``: the pairs whose arrival each action
    is; ``pair_arrive``, ``pair_depart``, ``state``: the pairs' actions and states) that
    start later than their robot's previous action ends (or than the robot can start)
    because of their pair's own dependency, for :func:`pair_gains` (any other binding
    dependency would leave the pair no gain). ``bound_by`` (int ``[A]``, any contents) is
    scratch: the dependency that set each action's start.

    Returns:
        (sum over robots of the predicted finish of their window's last action, s, ``now``
        for robots without one, or ``inf`` when the dependencies that are on have a cycle;
        the number of entries of ``waited``).
    """
    n = len(first)
    size = 0
    for r in range(n):
        for u in range(first[r], limit[r]):
            if not delivered[u]:
                pend[u] = 1
                finish[u] = now
                bound_by[u] = -1
                size += 1
    top = 0
    m = 0
    for r in range(n):
        pos[r] = first[r]
        chain[r] = -np.inf
        if first[r] < limit[r]:
            finish[first[r]] = now + start_delay[r]
            stack[top] = r
            top += 1
        for u in range(first[r], limit[r]):
            live_ptr[u] = m
            if pend[u] == 0:
                continue
            for e in range(succ_ptr[u], succ_ptr[u + 1]):
                q, w = succ_robot[e], succ[e]
                if edge_on[e] and first[q] <= w < limit[q] and pend[w] > 0:
                    pend[w] += 1
                    live[m] = w
                    m += 1
        live_end[r] = m
    done = num_waited = 0
    while top > 0:
        top -= 1
        r = stack[top]
        u, t, end = pos[r], chain[r], limit[r]
        while u < end:
            if pend[u] == 0:  # delivered out of order: no chain dependency across it
                u += 1
                t = -np.inf
                continue
            if pend[u] > 1:
                break
            f = max(t, finish[u]) + duration[u]
            finish[u] = f
            done += 1
            if gate[u] >= 0 and f - duration[u] > (t if t > -np.inf else now + start_delay[r]):
                b = bound_by[u]
                if _waits_on(u, b, gate[u], pair_arrive, pair_depart, state) or _waits_on(
                    u, b, gate_alt[u], pair_arrive, pair_depart, state
                ):  # the second robot's arrival, held by the first's departure
                    waited[num_waited] = u
                    num_waited += 1
            stop = live_ptr[u + 1] if u + 1 < end else live_end[r]
            for k in range(live_ptr[u], stop):
                w = live[k]
                if f > finish[w]:
                    finish[w] = f
                    bound_by[w] = u
                pend[w] -= 1
                if pend[w] == 1 and pos[robot_of[w]] == w:
                    stack[top] = robot_of[w]  # it was stopped there: take it up again
                    top += 1
            t = f
            u += 1
        pos[r], chain[r] = u, t
    total = 0.0
    for r in range(n):
        last = limit[r] - 1
        total += finish[last] if last >= first[r] and pend[last] > 0 else now
    for r in range(n):  # restore the scratch array
        for u in range(first[r], limit[r]):
            pend[u] = 0
    return (np.inf if done < size else total), num_waited


@njit(cache=True)
def pair_gains(
    now, start_delay, duration, finish, state, pair_arrive, pair_depart, pair_edge, edge_on,
    edge_src, in_ptr, in_pos, delivered, front, robot_of, first, limit, gate, gate_alt, gains,
    waited,
):  # fmt: skip  # pragma: no cover - compiled
    """Predicted gain (s) of reversing each fixed, unsettled pair; ``-inf`` for the others.

    With the predicted finish times ``finish`` of :func:`predict_finish`: the second robot
    waits ``S_s - R_s`` for the first (its predicted start of the shared visit minus the
    time it would be ready without the pair); reversed, it would pass right away and the
    first robot would wait ``max(0, R_s + visit_s - S_f)``. The gain is the difference, a
    local estimate that the caller checks against the whole prediction. Only pairs whose
    four actions lie inside the prediction window ``first[r]:limit[r]`` of their robot
    count (``gate``, ``gate_alt``: the pairs whose arrival each action is, or -1; the
    better of two counts when an arrival is the second of both); as in the prediction,
    dependencies from beyond the window are ignored. The second arrivals examined are
    ``waited`` (int ``[k]``: the pair arrivals :func:`predict_finish` saw wait), or every
    action of the window, robot by robot, when ``waited`` holds -1 alone.

    Returns:
        The ids of the pairs with a gain, ascending; ``gains`` (float ``[P]``, s) receives
        the gains.
    """
    gains[:] = -np.inf
    found = np.empty(64, dtype=np.int64)
    m = 0
    scan = len(waited) == 1 and waited[0] < 0
    for r in range(len(first) if scan else 1):
        lo, hi = (first[r], limit[r]) if scan else (0, len(waited))
        for i in range(lo, hi):
            a_s = i if scan else waited[i]
            g = _gain_at(
                a_s, gate[a_s], now, start_delay, duration, finish, state, pair_arrive,
                pair_depart, pair_edge, edge_on, edge_src, in_ptr, in_pos, delivered, front,
                robot_of, first, limit,
            )  # fmt: skip
            if gate_alt[a_s] >= 0:
                h = _gain_at(
                    a_s, gate_alt[a_s], now, start_delay, duration, finish, state,
                    pair_arrive, pair_depart, pair_edge, edge_on, edge_src, in_ptr, in_pos,
                    delivered, front, robot_of, first, limit,
                )  # fmt: skip
                if h[1] >= 0 and (g[1] < 0 or h[0] > g[0]):
                    g = h
            if g[1] < 0:
                continue
            gains[g[1]] = g[0]
            if m == len(found):
                found = np.concatenate((found, np.empty(m, dtype=np.int64)))
            found[m] = g[1]
            m += 1
    return np.sort(found[:m])


@njit(cache=True, inline="always")
def _gain_at(
    a_s, p, now, start_delay, duration, finish, state, pair_arrive, pair_depart, pair_edge,
    edge_on, edge_src, in_ptr, in_pos, delivered, front, robot_of, first, limit,
):  # fmt: skip  # pragma: no cover - compiled
    """(gain, pair) of :func:`pair_gains` with ``a_s`` the second arrival of ``p``, else (0, -1)."""
    none = (0.0, -1)
    if p < 0 or state[p] > 1:
        return none  # not a pair's arrival, or its pair is open
    f = state[p]
    s = 1 - f
    if pair_arrive[p, s] != a_s:
        return none  # the first robot's arrival
    r = robot_of[a_s]
    if delivered[a_s]:
        return none
    ready = now + start_delay[r]  # without the pair: after the robot's previous action
    if a_s > first[r] and not delivered[a_s - 1]:
        ready = finish[a_s - 1]
    start_s = finish[a_s] - duration[a_s]
    if start_s <= ready:
        return none  # no wait: the other dependencies only make it ready later
    a_f, d_s = pair_arrive[p, f], pair_depart[p, s]
    if a_f < front[robot_of[a_f]] or delivered[a_f]:
        return none  # settled: the first robot is released into the location
    if pair_depart[p, f] >= limit[robot_of[a_f]] or d_s >= limit[r]:
        return none  # beyond the prediction window
    for k in range(in_ptr[a_s], in_ptr[a_s + 1]):
        e = in_pos[k]
        u = edge_src[e]
        if e == pair_edge[p, f] or not edge_on[e] or delivered[u]:
            continue
        if u < limit[robot_of[u]]:
            ready = max(ready, finish[u])
    wait = start_s - ready
    if wait <= 0.0:
        return none
    start_f = finish[a_f] - duration[a_f]
    visit = finish[d_s] - start_s
    return wait - max(0.0, ready + visit - start_f), p


@njit(cache=True)
def _inside(u, delivered, robot_of, first, limit):  # pragma: no cover - compiled
    r = robot_of[u]
    return first[r] <= u < limit[r] and not delivered[u]


@njit(cache=True)
def raise_finish(
    base, finish, touched, duration, delivered, robot_of, first, limit, succ_ptr, succ,
    edge_on, add_src, add_dst, cap,
):  # fmt: skip  # pragma: no cover - compiled
    """Predicted finish times after adding dependencies to a prediction (incremental).

    ``base`` holds the finish times :func:`predict_finish` computed under ``edge_on`` over
    the window ``first[r]:limit[r]``. Adding the dependencies ``add_src[k] -> add_dst[k]``
    can only delay actions; the delays are pushed forward from the added targets along
    robot chains, the dependencies that are on and the added ones, so the cost is the size
    of the part that moves, not the window's. ``finish`` (float ``[A]``) must equal ``base``
    on entry and receives the new times; ``touched`` (int scratch, at least ``cap``
    entries) receives the actions that moved (restore ``finish`` from ``base`` there).

    Returns:
        (change of the sum over robots of the window's last finish, s; number of touched
        entries), the change ``inf`` when more than ``cap`` updates were needed (a cycle).
    """
    delta, count, updates = 0.0, 0, 0
    size = 8 * cap + len(add_src) + 1
    act = np.empty(size, dtype=np.int64)
    val = np.empty(size)
    top = 0
    for k in range(len(add_src)):
        u, w = add_src[k], add_dst[k]
        if _inside(u, delivered, robot_of, first, limit) and _inside(
            w, delivered, robot_of, first, limit
        ):
            act[top], val[top] = w, finish[u] + duration[w]
            top += 1
    while top > 0:
        top -= 1
        w, v = act[top], val[top]
        if v <= finish[w]:
            continue
        updates += 1
        if updates > cap:
            return np.inf, count
        if finish[w] == base[w]:
            touched[count] = w
            count += 1
        r = robot_of[w]
        if w == limit[r] - 1:
            delta += v - finish[w]
        finish[w] = v
        if top + succ_ptr[w + 1] - succ_ptr[w] + 1 + len(add_src) >= size:
            return np.inf, count  # out of stack: treated as a cycle (never accepted)
        nxt = w + 1
        if nxt < limit[r] and not delivered[nxt]:
            act[top], val[top] = nxt, v + duration[nxt]
            top += 1
        for e in range(succ_ptr[w], succ_ptr[w + 1]):
            x = succ[e]
            if edge_on[e] and _inside(x, delivered, robot_of, first, limit):
                act[top], val[top] = x, v + duration[x]
                top += 1
        for k in range(len(add_src)):
            x = add_dst[k]
            if add_src[k] == w and _inside(x, delivered, robot_of, first, limit):
                act[top], val[top] = x, v + duration[x]
                top += 1
    return delta, count
