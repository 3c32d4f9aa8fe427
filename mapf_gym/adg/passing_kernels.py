"""Compiled (numba) kernels of the switchable passing orders (:mod:`mapf_gym.adg.passing`).

* :func:`isolated_pairs`: which consecutive visits of a location become switchable pairs.
* :func:`reaches`: the incremental cycle check. Reversing a pair adds one dependency
  ``second's departure -> first's arrival``; it closes a cycle exactly when the first's
  arrival already reaches the second's departure. The search walks robot chains from the
  earliest action reached per robot (each action is scanned once per query) and never
  past the planned time ``bound``: every dependency except reversed ones goes forward in
  planned time, so beyond the latest source of a reversed one nothing can lead back.
* :func:`mark_bidirectional`: the BTPG marking of Su, Veerapaneni and Li (AAAI 2024).
* :func:`predict_finish`: predicted finish times of the remaining actions (longest paths);
  :func:`raise_finish` updates them incrementally when dependencies are added.
* :func:`pair_gains`: the local gain of reversing each pair; :func:`window_pairs`: the
  pairs inside the prediction window.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def isolated_pairs(loc, robot, arrive, depart):  # pragma: no cover - compiled
    """Pick switchable pairs among consecutive visits, at least one visit apart.

    The arguments are per visit, sorted by (location, passing order): ``loc`` the
    location, ``robot`` the robot, ``arrive`` and ``depart`` its arrival and departure
    action (-1: none).

    Returns:
        Index ``k`` of the first visit of each pair ``(k, k + 1)``, int ``[P]``.
    """
    out = np.empty(len(loc), dtype=np.int64)
    m = 0
    last = -3  # first visit of the last pair taken
    for k in range(len(loc) - 1):
        if loc[k + 1] != loc[k] or robot[k + 1] == robot[k]:
            continue
        if arrive[k] < 0 or depart[k + 1] < 0 or k - last < 3:
            continue  # pairs stay apart: a fixed visit between them orders both
        out[m] = k
        m += 1
        last = k
    return out[:m]


@njit(cache=True)
def reaches(
    source, target, skip, bound, budget, robot_of, ends, planned_time, succ_ptr, succ,
    edge_on, label, scanned_from, stack,
):  # fmt: skip  # pragma: no cover - compiled
    """Whether action ``source`` reaches action ``target`` over the dependencies that are on.

    Type-1 order (each robot's chain) and the successor entries with ``edge_on`` set count,
    except entry ``skip``. Actions planned later than ``bound`` are not expanded (exact
    when no dependency that is on leads back from later than ``bound``). At most
    ``budget`` actions are scanned; beyond it the answer is True (a cycle is assumed).
    ``label`` and ``scanned_from`` are int ``[N]`` scratch arrays equal to ``ends`` on
    entry and on return; ``stack`` is int scratch of at least ``N + 1 + E`` entries. The
    graph arrays are the tracker's (``robot_of``, ``ends``, ``planned_time``, successor
    rows ``succ_ptr`` / ``succ`` and their flags ``edge_on``).

    Returns:
        True when reached (or the budget ran out), else False.
    """
    tr = robot_of[target]
    r0 = robot_of[source]
    found = False
    if r0 == tr and source <= target:
        return True
    label[r0] = source
    stack[0] = r0
    top = 1
    touched = 1
    count = 0
    while top > 0 and not found:
        top -= 1
        r = stack[top]
        lo, hi = label[r], scanned_from[r]
        if lo >= hi:
            continue
        scanned_from[r] = lo
        for u in range(lo, hi):
            if planned_time[u] > bound:
                break
            count += 1
            if count > budget:
                found = True
                break
            for e in range(succ_ptr[u], succ_ptr[u + 1]):
                if e == skip or not edge_on[e]:
                    continue
                w = succ[e]
                q = robot_of[w]
                if w < label[q]:
                    if q == tr and w <= target:
                        found = True
                        break
                    label[q] = w
                    stack[top] = q
                    top += 1
                    touched += 1
            if found:
                break
    # restore the scratch arrays (every robot touched had its label lowered)
    for r in range(len(label)):
        if label[r] != ends[r] or scanned_from[r] != ends[r]:
            label[r] = ends[r]
            scanned_from[r] = ends[r]
    return found


@njit(cache=True)
def mark_bidirectional(
    order, pair_arrive, pair_depart, pair_edge, budget, robot_of, ends, planned_time,
    succ_ptr, succ, edge_on,
):  # fmt: skip  # pragma: no cover - compiled
    """BTPG marking: the pairs that may stay open without any orientation having a cycle.

    Pairs are tried in ``order`` (by the planned time of the second robot's departure, so
    that every reversed dependency already on starts no later than the current one's
    departure and :func:`reaches` may stop at it). A pair is marked when, with both
    directions of every marked pair on, its first robot's arrival does not reach its second
    robot's departure without the pair's own forward dependency. ``edge_on`` holds the
    forward flags and is updated (the reverse entries of marked pairs are turned on); the
    other arguments are the :class:`~mapf_gym.adg.passing.PassingOrders` arrays and the
    search budget of :func:`reaches`.

    Returns:
        bool ``[P]``: marked.
    """
    n = len(ends)
    label = ends.copy()
    scanned = ends.copy()
    stack = np.empty(n + 1 + len(succ), dtype=np.int64)
    marked = np.zeros(len(pair_arrive), dtype=np.bool_)
    for p in order:
        a0, d1 = pair_arrive[p, 0], pair_depart[p, 1]
        bound = planned_time[d1]
        hit = reaches(
            a0, d1, pair_edge[p, 0], bound, budget, robot_of, ends, planned_time, succ_ptr,
            succ, edge_on, label, scanned, stack,
        )  # fmt: skip
        if not hit:
            marked[p] = True
            edge_on[pair_edge[p, 1]] = True
    return marked


@njit(cache=True)
def predict_finish(
    now, start_delay, duration, delivered, robot_of, first, limit, succ_ptr, succ, edge_on,
    finish, inside, indeg, start,
):  # fmt: skip  # pragma: no cover - compiled
    """Predicted finish time of the actions in a receding window (longest paths, Kahn order).

    The window of robot ``r`` is its actions ``first[r]:limit[r]`` (its first undelivered
    action on); dependencies from or to actions outside every window are ignored. Each
    robot's first undelivered action starts no earlier than ``now + start_delay[r]``; every
    action starts when its robot's previous action and its dependencies that are on have
    finished, and lasts ``duration`` (s). ``finish`` (float ``[A]``) receives the
    predicted finish times of the window's actions; the other arguments are the tracker's
    state and graph arrays. ``inside`` (bool), ``indeg`` (int) and ``start`` (float) are
    ``[A]`` scratch arrays, all False / 0 on entry and on return (only the window's entries
    are touched, so a call costs O(window), not O(A)).

    Returns:
        Sum over robots of the predicted finish of their window's last action (s; ``now``
        for robots without one), or ``inf`` when the dependencies that are on have a cycle.
    """
    n = len(first)
    a = len(robot_of)
    size = 0
    for r in range(n):
        for u in range(first[r], limit[r]):
            if not delivered[u]:
                inside[u] = True
                size += 1
    queue = np.empty(size + 1, dtype=np.int64)
    for r in range(n):
        for u in range(first[r], limit[r]):
            if not inside[u]:
                continue
            start[u] = now + start_delay[r] if u == first[r] else now
            if u + 1 < limit[r] and inside[u + 1]:
                indeg[u + 1] += 1
            for e in range(succ_ptr[u], succ_ptr[u + 1]):
                if edge_on[e] and inside[succ[e]]:
                    indeg[succ[e]] += 1
    head = tail = 0
    for r in range(n):
        for u in range(first[r], limit[r]):
            if inside[u] and indeg[u] == 0:
                queue[tail] = u
                tail += 1
    while head < tail:
        u = queue[head]
        head += 1
        f = start[u] + duration[u]
        finish[u] = f
        nxt = u + 1
        if nxt < a and inside[nxt] and robot_of[nxt] == robot_of[u]:
            start[nxt] = max(start[nxt], f)
            indeg[nxt] -= 1
            if indeg[nxt] == 0:
                queue[tail] = nxt
                tail += 1
        for e in range(succ_ptr[u], succ_ptr[u + 1]):
            w = succ[e]
            if edge_on[e] and inside[w]:
                start[w] = max(start[w], f)
                indeg[w] -= 1
                if indeg[w] == 0:
                    queue[tail] = w
                    tail += 1
    total = 0.0
    for r in range(n):
        last = limit[r] - 1
        total += finish[last] if last >= first[r] and inside[last] else now
    for r in range(n):  # restore the scratch arrays
        for u in range(first[r], limit[r]):
            inside[u] = False
            indeg[u] = 0
            start[u] = 0.0
    return np.inf if head < size else total


@njit(cache=True)
def pair_gains(
    now, start_delay, duration, finish, state, pair_arrive, pair_depart, pair_edge, edge_on,
    edge_src, in_ptr, in_pos, delivered, front, robot_of, limit, pairs,
):  # fmt: skip  # pragma: no cover - compiled
    """Predicted gain (s) of reversing each fixed, unsettled pair; ``-inf`` for the others.

    With the predicted finish times ``finish`` of :func:`predict_finish`: the second robot
    waits ``S_s - R_s`` for the first (its predicted start of the shared visit minus the
    time it would be ready without the pair); reversed, it would pass right away and the
    first robot would wait ``max(0, R_s + visit_s - S_f)``. The gain is the difference, a
    local estimate that the caller checks against the whole prediction. Only pairs whose
    four actions lie inside the prediction window (before ``limit`` of their robot) count,
    and only those listed in ``pairs``.
    """
    gains = np.full(len(state), -np.inf)
    for p in pairs:
        f = state[p]
        if f > 1:
            continue  # open
        s = 1 - f
        a_f, a_s, d_s = pair_arrive[p, f], pair_arrive[p, s], pair_depart[p, s]
        if a_f < front[robot_of[a_f]] or delivered[a_f] or delivered[a_s]:
            continue  # settled: the first robot is released into the location
        if pair_depart[p, f] >= limit[robot_of[a_f]] or d_s >= limit[robot_of[a_s]]:
            continue  # beyond the prediction window
        r = robot_of[a_s]
        ready = now + start_delay[r]
        if a_s > 0 and robot_of[a_s - 1] == r and not delivered[a_s - 1]:
            ready = finish[a_s - 1]
        for k in range(in_ptr[a_s], in_ptr[a_s + 1]):
            e = in_pos[k]
            if e == pair_edge[p, f] or not edge_on[e] or delivered[edge_src[e]]:
                continue
            ready = max(ready, finish[edge_src[e]])
        start_s = finish[a_s] - duration[a_s]
        wait = start_s - ready
        if wait <= 0.0:
            continue
        start_f = finish[a_f] - duration[a_f]
        visit = finish[d_s] - start_s
        gains[p] = wait - max(0.0, ready + visit - start_f)
    return gains


@njit(cache=True)
def window_pairs(gate, first, limit, num_pairs):  # pragma: no cover - compiled
    """Pairs with an arrival among the actions ``first[r]:limit[r]`` of some robot ``r``.

    Returns:
        Their ids, int ``[k]``, ascending.
    """
    seen = np.zeros(num_pairs, dtype=np.bool_)
    for r in range(len(first)):
        for u in range(first[r], limit[r]):
            if gate[u] >= 0:
                seen[gate[u]] = True
    return np.flatnonzero(seen)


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
