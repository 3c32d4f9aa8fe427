"""PIBT as LaCAM's configuration generator (Okumura, AIJ 2022; AAAI 2023), numba-compiled.

:func:`next_config` computes one joint step of every robot on the standard model: first the
robots fixed by a LaCAM constraint (``who[d]`` must move to ``where[d]``), then the others
in priority order, each by Priority Inheritance with Backtracking:

* a robot tries its current cell's neighbours and the wait, nearest to its goal first (ties
  broken at random);
* it skips a cell another robot already claimed for the next step, and a cell whose current
  occupant already decided to move into the robot's cell (a swap);
* when the chosen cell is held by a robot that has not moved yet, that robot inherits the
  priority and must move away first (recursively); if it cannot, the next cell is tried;
* a robot that cannot move anywhere stays, and its parent tries its next cell;
* the swap rule of LaCAM* (Okumura, IJCAI 2023): when two robots meet head-on in a corridor
  (or one must get past another) and pulling back reaches a junction, the robot reverses its
  preference, retreats, and the other follows into its cell, so they can pass at the junction
  instead of blocking each other.

The recursion runs on an explicit stack. Vertex and swap conflicts are excluded by
construction; rotations (three or more robots moving in a cycle) are allowed, as in
standard MAPF.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.planners.heuristics import moves_and_stay

#: Cells per robot and step: four neighbours and the wait.
BRANCH = 5


@nb.njit(cache=True, inline="always")
def _xorshift(state):  # pragma: no cover - compiled
    state ^= (state << np.uint64(13)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    state ^= state >> np.uint64(7)
    state ^= (state << np.uint64(17)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    return state


@nb.njit(cache=True)
def sort_by_keys(keys, items, m):  # pragma: no cover - compiled
    """Sort ``items[:m]`` by ascending ``keys[:m]`` in place (insertion sort: m <= 5)."""
    for j in range(1, m):
        kj = keys[j]
        cj = items[j]
        i = j - 1
        while i >= 0 and keys[i] > kj:
            keys[i + 1] = keys[i]
            items[i + 1] = items[i]
            i -= 1
        keys[i + 1] = kj
        items[i + 1] = cj


@nb.njit(cache=True)
def _candidates(agent, here, nbr, dist, rng, out_c):  # pragma: no cover - compiled
    """Cells robot ``agent`` may take from ``here``, nearest to its goal first; their count."""
    keys = np.empty(BRANCH, np.float64)
    m = moves_and_stay(nbr, here, out_c)
    for j in range(m):
        rng[0] = _xorshift(rng[0])
        tie = (rng[0] >> np.uint64(11)) * (1.0 / 9007199254740992.0)
        keys[j] = dist[agent, out_c[j]] + tie
    sort_by_keys(keys, out_c, m)
    return m


@nb.njit(cache=True)
def _corridor_step(v_back, v, nbr, deg, occ_now, goals):  # pragma: no cover - compiled
    """Free ways on from ``v`` (not back to ``v_back``, not into a parked dead end); one of them."""
    count = 0
    way = -1
    for d in range(4):
        u = nbr[v, d]
        if u < 0 or u == v_back:
            continue
        a = occ_now[u]
        if deg[u] == 1 and a >= 0 and goals[a] == u:
            continue
        count += 1
        way = u
    return count, way


@nb.njit(cache=True)
def _swap_required(pusher, puller, v_pusher, v_puller, nbr, deg, occ_now, goals, dist):
    """Whether ``pusher`` (at ``v_pusher``) and ``puller`` can only pass each other by a swap.

    Pulls ``puller`` back along the corridor while that brings ``pusher`` nearer its goal; a
    junction on the way means the two can pass there instead.
    """  # pragma: no cover - compiled
    for _ in range(deg.shape[0]):
        if dist[pusher, v_puller] >= dist[pusher, v_pusher]:
            break
        count, way = _corridor_step(v_pusher, v_puller, nbr, deg, occ_now, goals)
        if count >= 2:
            return False
        if count <= 0:
            break
        v_pusher = v_puller
        v_puller = way
    nearer = dist[puller, v_pusher] < dist[puller, v_puller]
    return nearer and (
        dist[pusher, v_pusher] == 0 or dist[pusher, v_puller] < dist[pusher, v_pusher]
    )


@nb.njit(cache=True)
def _swap_possible(v_pusher0, v_puller0, nbr, deg, occ_now, goals):  # pragma: no cover
    """Whether pulling back from ``v_puller0`` reaches a junction (room to swap) in time."""
    v_pusher = v_pusher0
    v_puller = v_puller0
    for _ in range(deg.shape[0]):
        if v_puller == v_pusher0:
            return False
        count, way = _corridor_step(v_pusher, v_puller, nbr, deg, occ_now, goals)
        if count >= 2:
            return True
        if count <= 0:
            return False
        v_pusher = v_puller
        v_puller = way
    return False


@nb.njit(cache=True)
def _swap_partner(i, best, q_from, q_to, nbr, deg, occ_now, goals, dist):  # pragma: no cover
    """The robot robot ``i`` should swap with (it retreats, the partner follows), or -1.

    ``best`` is ``i``'s preferred next cell. Case one: the robot there comes head-on in a
    corridor. Case two: a neighbour behind must get past ``i`` towards ``best``.
    """
    here = q_from[i]
    if best == here:
        return -1
    aj = occ_now[best]
    if aj >= 0 and q_to[aj] < 0:
        if _swap_required(i, aj, here, best, nbr, deg, occ_now, goals, dist) and _swap_possible(
            best, here, nbr, deg, occ_now, goals
        ):
            return aj
    for d in range(4):
        u = nbr[here, d]
        if u < 0:
            continue
        ak = occ_now[u]
        if ak < 0 or best == q_from[ak]:
            continue
        if _swap_required(ak, i, here, best, nbr, deg, occ_now, goals, dist) and _swap_possible(
            best, here, nbr, deg, occ_now, goals
        ):
            return ak
    return -1


@nb.njit(cache=True)
def _open_frame(top, i, w, st_a, st_k, st_n, st_s, cand):  # pragma: no cover - compiled
    """Push robot ``i`` on the PIBT stack: sorted cells, reversed when it should swap."""
    q_from, q_to, nbr, deg, dist, occ_now, goals, rng = w
    st_a[top] = i
    st_k[top] = 0
    m = _candidates(i, q_from[i], nbr, dist, rng, cand[top])
    st_n[top] = m
    partner = _swap_partner(i, cand[top, 0], q_from, q_to, nbr, deg, occ_now, goals, dist)
    st_s[top] = partner
    if partner >= 0:
        cand[top, :m] = cand[top, :m][::-1].copy()


@nb.njit(cache=True)
def _pibt(root, w, occ_nxt, st_a, st_k, st_n, st_s, cand):  # pragma: no cover - compiled
    """PIBT from robot ``root`` on an explicit stack (``w``: the shared arrays).

    Returns False when every cell failed, the wait included (the robot then stays anyway).
    """
    q_from, q_to, occ_now = w[0], w[1], w[5]
    top = 0
    _open_frame(0, root, w, st_a, st_k, st_n, st_s, cand)
    result = False
    returning = False
    while top >= 0:
        i = st_a[top]
        if returning:
            if result:  # the child moved away: this robot keeps its chosen cell
                _pull(top, i, q_from, q_to, occ_nxt, st_k, st_s)
                top -= 1
                continue
            returning = False
        pushed = False
        while st_k[top] < st_n[top]:
            u = cand[top, st_k[top]]
            st_k[top] += 1
            if occ_nxt[u] >= 0:
                continue
            ak = occ_now[u]
            if ak >= 0 and q_to[ak] == q_from[i]:
                continue
            occ_nxt[u] = i
            q_to[i] = u
            if ak >= 0 and ak != i and q_to[ak] < 0:
                top += 1
                _open_frame(top, ak, w, st_a, st_k, st_n, st_s, cand)
                pushed = True
                break
            _pull(top, i, q_from, q_to, occ_nxt, st_k, st_s)
            result = True
            returning = True
            top -= 1
            break
        if pushed or returning:
            continue
        occ_nxt[q_from[i]] = i  # every cell failed: stay
        q_to[i] = q_from[i]
        result = False
        returning = True
        top -= 1
    return result


@nb.njit(cache=True)
def _pull(top, i, q_from, q_to, occ_nxt, st_k, st_s):  # pragma: no cover - compiled
    """After robot ``i`` retreated to its first (reversed) cell, its swap partner follows."""
    partner = st_s[top]
    if st_k[top] == 1 and partner >= 0 and q_to[partner] < 0 and occ_nxt[q_from[i]] < 0:
        q_to[partner] = q_from[i]
        occ_nxt[q_from[i]] = partner


@nb.njit(cache=True)
def next_config(q_from, q_to, order, who, where, nbr, deg, goals, dist, occ_now, occ_nxt, seed):
    """One joint step from ``q_from`` into ``q_to`` (int32 ``[n]`` flat cells).

    Args:
        q_from: current cell per robot.
        q_to: output, next cell per robot.
        order: robots by decreasing priority.
        who: robots fixed by the LaCAM constraint (int32 ``[depth]``).
        where: their cells: robot ``who[d]`` moves to ``where[d]``.
        nbr: int32 ``[cells, 4]`` neighbour table (-1 for none).
        deg: int32 ``[cells]`` number of neighbours.
        goals: int32 ``[n]`` goal cell per robot.
        dist: int32 ``[n, cells]`` distance of each cell to each robot's goal.
        occ_now: int32 ``[cells]`` scratch, all -1 (restored on return).
        occ_nxt: int32 ``[cells]`` scratch, all -1 (restored on return).
        seed: uint64 seed of the tie-breaking.

    Returns:
        Whether a conflict-free step satisfying the constraint was found.
    """  # pragma: no cover - compiled
    n = q_from.shape[0]
    for i in range(n):
        q_to[i] = -1
        occ_now[q_from[i]] = i
    ok = True
    for d in range(who.shape[0]):
        i = who[d]
        v = where[d]
        if occ_nxt[v] >= 0:
            ok = False
            break
        ak = occ_now[v]
        if ak >= 0 and q_to[ak] == q_from[i]:  # swap with a constrained robot
            ok = False
            break
        occ_nxt[v] = i
        q_to[i] = v
    if ok:
        rng = np.empty(1, np.uint64)
        rng[0] = np.uint64(seed) | np.uint64(1)
        st_a = np.empty(n, np.int64)
        st_k = np.empty(n, np.int64)
        st_n = np.empty(n, np.int64)
        st_s = np.empty(n, np.int64)
        cand = np.empty((n, BRANCH), np.int64)
        w = (q_from, q_to, nbr, deg, dist, occ_now, goals, rng)
        for j in range(n):
            i = order[j]
            if q_to[i] < 0:
                # False only when even the wait failed: a constrained robot takes its cell
                if not _pibt(i, w, occ_nxt, st_a, st_k, st_n, st_s, cand):
                    ok = False
                    break
    for i in range(n):
        occ_now[q_from[i]] = -1
        if q_to[i] >= 0:
            occ_nxt[q_to[i]] = -1
    return ok
