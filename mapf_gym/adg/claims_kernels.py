"""Compiled (numba) kernels of claims on passing orders (:mod:`mapf_gym.adg.claims`).

A robot *faces a pass* when its frontier (first action not released) is its arrival into
the shared location of a pair, and the pair's dependency is the only one that action
still waits on, with the pass undecided: the pair is open, or fixed with this robot
second and the first robot not yet released into the location. Claiming it releases the
robot into the location now: an open pair is fixed with the claimant first (as the BTPG
delivery does for a robot near it), a fixed pair is flipped (only if the incremental
cycle check of :func:`~mapf_gym.adg.passing_kernels.reaches` finds no cycle).

* :func:`pass_table`: which pass every robot faces and whether a claim is legal.
* :func:`claim_passes`: apply the claims of a batch of robots atomically.

``state`` is the tracker's :attr:`~mapf_gym.adg.ADGTracker.kernel_state`; ``scratch`` is
``(label, scanned_from, stack)`` of :func:`~mapf_gym.adg.passing_kernels.reaches`.
"""

from __future__ import annotations

from numba import njit

from mapf_gym.adg.arrays import PAIR_FORWARD, PAIR_OPEN
from mapf_gym.adg.passing_kernels import reaches
from mapf_gym.adg.tracker_kernels import (
    K_DELIVERED,
    K_EDGE_ON,
    K_ENDS,
    K_GATE,
    K_PAIR_ARRIVE,
    K_PAIR_EDGE,
    K_PAIR_STATE,
    K_PENDING,
    K_RELEASED_END,
    K_ROBOT,
    K_SUCC,
    K_SUCC_PTR,
    advance_front,
    flip_kernel,
)


@njit(cache=True)
def facing(r, state):  # pragma: no cover - compiled
    """``(pair, side)`` of the undecided pass robot ``r`` waits to enter, or ``(-1, -1)``."""
    front, pending = state[K_RELEASED_END], state[K_PENDING]
    g = front[r]
    if g >= state[K_ENDS][r]:
        return -1, -1
    p = state[K_GATE][g]
    if p < 0 or pending[g] != 1:
        return -1, -1
    arrive = state[K_PAIR_ARRIVE]
    side = 0 if arrive[p, 0] == g else 1
    st = state[K_PAIR_STATE][p]
    if st == PAIR_OPEN:
        return p, side
    if st == side:
        return -1, -1  # it passes first: what it waits on is another dependency
    a_first = arrive[p, st]
    if a_first < front[state[K_ROBOT][a_first]] or state[K_DELIVERED][a_first]:
        return -1, -1  # settled: the first robot is released into the location
    return p, side


@njit(cache=True)
def _acyclic_flip(
    p, state, max_back, budget, planned_time, pair_depart, scratch
):  # fmt: skip  # pragma: no cover - compiled
    """Whether flipping fixed pair ``p`` closes no cycle (the incremental check)."""
    first = state[K_PAIR_STATE][p]
    a_first, d_second = state[K_PAIR_ARRIVE][p, first], pair_depart[p, 1 - first]
    bound = max(planned_time[d_second], max_back)
    return not reaches(
        a_first, d_second, state[K_PAIR_EDGE][p, first], bound, budget, state[K_ROBOT],
        state[K_ENDS], planned_time, state[K_SUCC_PTR], state[K_SUCC], state[K_EDGE_ON],
        scratch[0], scratch[1], scratch[2],
    )  # fmt: skip


@njit(cache=True)
def pass_table(
    state, max_back, budget, planned_time, pair_depart, scratch, pair, side, legal
):  # fmt: skip  # pragma: no cover - compiled
    """Fill, per robot, the pass it faces (``pair``, ``side``; -1: none) and ``legal``.

    ``legal[r]``: claiming now is allowed: the pair is open (any direction of a BTPG pair
    is acyclic), or it is fixed and its flip closes no cycle (``max_back``: the tracker's
    latest planned source time of a dependency going back in planned time; ``budget``:
    most actions one check scans).
    """
    for r in range(len(pair)):
        p, s = facing(r, state)
        pair[r], side[r] = p, s
        legal[r] = False
        if p >= 0:
            if state[K_PAIR_STATE][p] == PAIR_OPEN:
                legal[r] = True
            else:
                legal[r] = _acyclic_flip(p, state, max_back, budget, planned_time,
                                         pair_depart, scratch)  # fmt: skip


@njit(cache=True)
def claim_passes(
    want, state, max_back, budget, planned_time, pair_depart, scratch, changed, claimed
):  # fmt: skip  # pragma: no cover - compiled
    """Apply the claims of the robots with ``want`` set, atomically, in a fixed order.

    Claims by the plan's first robot of a pair (side 0) go first, then side 1, each in
    robot order; each is checked when its turn comes, so when both robots of a pair claim
    in one batch the plan's first one wins and the other's claim finds the pass decided.
    An illegal claim changes nothing.

    Returns:
        The new ``max_back`` (flips to the reversed direction raise it); ``claimed[r]`` is
        set for each claim applied and ``changed[r]`` for each robot whose releases grew.
    """
    pstate, edge_on, pending = state[K_PAIR_STATE], state[K_EDGE_ON], state[K_PENDING]
    for phase in range(2):
        for r in range(len(want)):
            if not want[r]:
                continue
            p, s = facing(r, state)
            if p < 0 or s != phase:
                continue
            if pstate[p] == PAIR_OPEN:
                pstate[p] = s  # 0 = FORWARD, 1 = REVERSED: fixed from now on
                edge_on[state[K_PAIR_EDGE][p, 1 - s]] = False
                pending[state[K_RELEASED_END][r]] -= 1
                advance_front(r, state)
                changed[r] = claimed[r] = True
            elif _acyclic_flip(p, state, max_back, budget, planned_time, pair_depart, scratch):
                if flip_kernel(p, state, changed):
                    claimed[r] = True
                    if pstate[p] != PAIR_FORWARD:
                        max_back = max(max_back, planned_time[pair_depart[p, 1]])
    return max_back
