"""Joint MDD search: can two robots both follow their MDDs without colliding? (DG, WDG).

Two robots are *dependent* when no pair of paths, one from each robot's MDD
(:mod:`~mapf_gym.planners.mdd`), is free of vertex and swap conflicts; they then need a
combined cost above the sum of their current costs (the DG heuristic of Felner et al. 2018,
for ``k = 0``). The joint MDD is searched depth first over ``(time, state a, state b)``: the
common independent case stops at the first conflict-free joint path instead of building
every joint level.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.planners.mdd import MDD


def dependent(mdd_a: MDD, mdd_b: MDD, succ: np.ndarray, cell_of: np.ndarray, k: int = 0) -> bool:
    """Whether two robots cannot both follow their MDDs without a vertex or swap conflict.

    The robot that arrives first waits at its goal. MDD edges are taken as every successor
    pair between consecutive levels (edge constraints are not re-checked), which can only make
    robots look independent: the heuristic stays admissible. For ``k = 1`` a conflict is also
    one robot entering the cell the other occupied one step before: a 1-robust conflict
    spans two consecutive timesteps, so checking each joint move finds every one.

    Raises:
        ValueError: for ``k > 1`` (a k-robust conflict spans more than one joint move).
    """
    if k not in (0, 1):
        raise ValueError(f"the joint MDD test covers k = 0 and k = 1, got k = {k}")
    return bool(
        _dependent_kernel(
            mdd_a.flat, mdd_a.offsets, mdd_b.flat, mdd_b.offsets, succ, cell_of, k == 1
        )
    )


@nb.njit(cache=True)
def _children(flat, off, state, t, succ, kids):  # pragma: no cover - compiled
    """Write the MDD children of ``state`` (at level ``t - 1``) at level ``t``; return the count.

    Past the robot's cost it waits at its goal, so its only child is itself.
    """
    if t > len(off) - 2:
        kids[0] = state
        return 1
    lo, hi = off[t], off[t + 1]
    n = 0
    for j in range(succ.shape[1]):
        x = succ[state, j]
        if x < 0:
            continue
        i = lo + np.searchsorted(flat[lo:hi], x)
        if i < hi and flat[i] == x:
            kids[n] = x
            n += 1
    return n


@nb.njit(cache=True)
def _dependent_kernel(fa, oa, fb, ob, succ, cell_of, robust):  # pragma: no cover - compiled
    """Depth-first joint search; True when no conflict-free joint path reaches the horizon."""
    n_states = succ.shape[0]
    horizon = max(len(oa) - 2, len(ob) - 2)
    if cell_of[fa[0]] == cell_of[fb[0]]:
        return True
    if horizon == 0:
        return False
    width = succ.shape[1]
    kids_a = np.empty(width, np.int64)
    kids_b = np.empty(width, np.int64)
    cap = 256
    stack = np.empty((cap, 3), np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2] = 0, fa[0], fb[0]
    size = 1
    seen = {np.int64(0)}
    seen.clear()
    while size > 0:
        size -= 1
        t, sa, sb = stack[size, 0], stack[size, 1], stack[size, 2]
        na = _children(fa, oa, sa, t + 1, succ, kids_a)
        nk = _children(fb, ob, sb, t + 1, succ, kids_b)
        for i in range(na):
            a2 = kids_a[i]
            for j in range(nk):
                b2 = kids_b[j]
                if cell_of[a2] == cell_of[b2]:
                    continue
                if cell_of[a2] == cell_of[sb] and cell_of[b2] == cell_of[sa]:
                    continue
                if robust and (cell_of[a2] == cell_of[sb] or cell_of[b2] == cell_of[sa]):
                    continue
                if t + 1 == horizon:
                    return False
                key = ((t + 1) * n_states + a2) * n_states + b2
                if key in seen:
                    continue
                seen.add(key)
                if size == cap:
                    cap *= 2
                    bigger = np.empty((cap, 3), np.int64)
                    bigger[:size] = stack[:size]
                    stack = bigger
                stack[size, 0], stack[size, 1], stack[size, 2] = t + 1, a2, b2
                size += 1
    return True
