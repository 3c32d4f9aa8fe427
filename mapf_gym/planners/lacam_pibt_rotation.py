"""PIBT on the rotation model: LaCAM's configuration generator over (cell, heading) states.

A state is ``cell * 4 + heading`` (headings 0 N, 1 E, 2 S, 3 W; the forward move from cell
``c`` facing ``h`` goes to ``nbr[c, h]``), as in :mod:`mapf_gym.planners.heuristics`. Each
timestep a robot moves one cell forward, turns 90 degrees left or right in place, or waits.
:func:`next_config` computes one joint step of every robot, as the standard model's
:func:`mapf_gym.planners.lacam_pibt.next_config` does: first the robots fixed by a LaCAM
constraint (``who[d]`` must take state ``where[d]``), then the others in priority order, each
by Priority Inheritance with Backtracking over its four actions, nearest to its goal first
(by the rotation-aware distance, so a robot turns towards its way before it drives; ties at
random, the wait first among equals). Conflicts are on cells: no two robots hold one cell in
one step, and no two swap cells. A robot asked to make room must leave its cell, so it can
only drive forward; turning in place does not free the cell. One that cannot drive forward
turns instead towards a free neighbour, so it can make room in the next step (without this,
two robots meeting head-on would wait for each other for ever). Following into a cell that
is being vacated is allowed, as in the standard model with ``k = 0``.

The corridor swap rule of LaCAM* is not used here: retreating with rotations takes turns in
place first, so the partner could not follow in the same step.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.planners.lacam_pibt import _xorshift, sort_by_keys

#: States per robot and step: forward, turn left, turn right, wait.
BRANCH = 4


def successors(state: int, nbr: np.ndarray) -> list[int]:
    """The states one timestep from ``state``: forward (if a cell is there), turns, wait.

    >>> successors(0 * 4 + 1, np.array([[-1, 1, -1, -1], [-1, -1, -1, 0]]))  # cell 0 east
    [5, 2, 0, 1]
    """
    cell, head = state >> 2, state & 3
    out = [cell * 4 + ((head + 1) & 3), cell * 4 + ((head + 3) & 3), state]
    ahead = int(nbr[cell, head])
    return ([ahead * 4 + head] if ahead >= 0 else []) + out


@nb.njit(cache=True)
def _candidates(agent, s, nbr, dist, rng, out):  # pragma: no cover - compiled
    """States robot ``agent`` may take from state ``s``, nearest to its goal first; count."""
    keys = np.empty(BRANCH, np.float64)
    c = s >> 2
    h = s & 3
    m = 0
    u = nbr[c, h]
    if u >= 0:
        out[m] = u * 4 + h
        m += 1
    out[m] = c * 4 + ((h + 1) & 3)
    out[m + 1] = c * 4 + ((h + 3) & 3)
    out[m + 2] = s
    m += 3
    for j in range(m):
        rng[0] = _xorshift(rng[0])
        tie = (rng[0] >> np.uint64(11)) * (0.5 / 9007199254740992.0)
        keys[j] = dist[agent, out[j]] + (0.0 if out[j] == s else 0.25 + tie)
    sort_by_keys(keys, out, m)
    return m


@nb.njit(cache=True)
def _blocked(i, s, q_from, q_to, occ_now, occ_nxt):  # pragma: no cover - compiled
    """Whether robot ``i`` cannot take state ``s``: its cell is claimed, or it is a swap."""
    u = s >> 2
    if occ_nxt[u] >= 0:
        return True
    ak = occ_now[u]
    return ak >= 0 and ak != i and q_to[ak] >= 0 and (q_to[ak] >> 2) == (q_from[i] >> 2)


@nb.njit(cache=True)
def _make_room(i, s, nbr, dist, occ_now, occ_nxt):  # pragma: no cover - compiled
    """The state of a robot asked to make room that cannot: a turn towards a free cell.

    It stays in its cell this step, facing a neighbour that is empty now and unclaimed (the
    nearest to its goal of the two 90 degree turns), so it can leave next step. If neither
    turn faces one but the cell behind is free, it starts turning round (in a corridor); else
    it waits as it is.
    """
    c = s >> 2
    best = s
    best_d = np.inf
    for turn in (1, 3):
        h = ((s & 3) + turn) & 3
        u = nbr[c, h]
        if u >= 0 and occ_now[u] < 0 and occ_nxt[u] < 0 and dist[i, u * 4 + h] < best_d:
            best_d = dist[i, u * 4 + h]
            best = c * 4 + h
    back = nbr[c, ((s & 3) + 2) & 3]
    if best == s and back >= 0 and occ_now[back] < 0 and occ_nxt[back] < 0:
        best = c * 4 + (((s & 3) + 1) & 3)
    return best


@nb.njit(cache=True)
def _pibt(root, q_from, q_to, nbr, dist, occ_now, occ_nxt, rng, st_a, st_k, st_n, cand):
    """PIBT from robot ``root`` on an explicit stack.

    Returns False when every action failed, the wait included (the robot then stays anyway).
    """  # pragma: no cover - compiled
    top = 0
    st_a[0] = root
    st_k[0] = 0
    st_n[0] = _candidates(root, q_from[root], nbr, dist, rng, cand[0])
    result = False
    returning = False
    while top >= 0:
        i = st_a[top]
        if returning:
            if result:  # the robot asked to make room moved away: keep the chosen state
                top -= 1
                continue
            returning = False
        pushed = False
        while st_k[top] < st_n[top]:
            s = cand[top, st_k[top]]
            st_k[top] += 1
            if _blocked(i, s, q_from, q_to, occ_now, occ_nxt):
                continue
            u = s >> 2
            ak = occ_now[u]
            occ_nxt[u] = i
            q_to[i] = s
            if ak >= 0 and ak != i and q_to[ak] < 0:
                top += 1
                st_a[top] = ak
                st_k[top] = 0
                st_n[top] = _candidates(ak, q_from[ak], nbr, dist, rng, cand[top])
                pushed = True
                break
            result = True
            returning = True
            top -= 1
            break
        if pushed or returning:
            continue
        occ_nxt[q_from[i] >> 2] = i  # every action failed: stay
        q_to[i] = q_from[i] if top == 0 else _make_room(i, q_from[i], nbr, dist, occ_now, occ_nxt)
        result = False
        returning = True
        top -= 1
    return result


@nb.njit(cache=True)
def next_config(q_from, q_to, order, who, where, nbr, dist, occ_now, occ_nxt, seed):
    """One joint step from ``q_from`` into ``q_to`` (int32 ``[n]`` states ``cell * 4 + h``).

    Args:
        q_from: current state per robot.
        q_to: output, next state per robot.
        order: robots by decreasing priority.
        who: robots fixed by the LaCAM constraint (int32 ``[depth]``).
        where: their states: robot ``who[d]`` takes ``where[d]`` (one of its successors).
        nbr: int32 ``[cells, 4]`` neighbour table (-1 for none), indexed by heading.
        dist: int32 ``[n, 4 * cells]`` distance of each state to each robot's goal cell.
        occ_now: int32 ``[cells]`` scratch, all -1 (restored on return).
        occ_nxt: int32 ``[cells]`` scratch, all -1 (restored on return).
        seed: uint64 seed of the tie-breaking.

    Returns:
        Whether a conflict-free step satisfying the constraint was found.
    """  # pragma: no cover - compiled
    n = q_from.shape[0]
    for i in range(n):
        q_to[i] = -1
        occ_now[q_from[i] >> 2] = i
    ok = True
    for d in range(who.shape[0]):
        i = who[d]
        if _blocked(i, where[d], q_from, q_to, occ_now, occ_nxt):
            ok = False
            break
        occ_nxt[where[d] >> 2] = i
        q_to[i] = where[d]
    if ok:
        rng = np.empty(1, np.uint64)
        rng[0] = np.uint64(seed) | np.uint64(1)
        st_a = np.empty(n, np.int64)
        st_k = np.empty(n, np.int64)
        st_n = np.empty(n, np.int64)
        cand = np.empty((n, BRANCH), np.int64)
        for j in range(n):
            i = order[j]
            if q_to[i] < 0:
                # False only when even the wait failed: a constrained robot takes its cell
                if not _pibt(i, q_from, q_to, nbr, dist, occ_now, occ_nxt, rng, st_a, st_k,
                             st_n, cand):  # fmt: skip
                    ok = False
                    break
    for i in range(n):
        occ_now[q_from[i] >> 2] = -1
        if q_to[i] >= 0:
            occ_nxt[q_to[i] >> 2] = -1
    return ok
