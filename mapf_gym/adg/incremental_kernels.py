"""Numba kernel of :class:`~mapf_gym.adg.incremental.IncrementalFeatures`: chain finishes.

:func:`chain_finish` computes the nominal chain finishes of
:func:`~mapf_gym.adg._kernels.dense_features` (the values of ``longest_chains`` on the built
ADG) from a time rank on: the finishes of the earlier actions are given (they do not depend
on any later action), so after a change of a few robots' paths only the actions from the
earliest changed planned time on are computed again.
"""

from __future__ import annotations

import numba
import numpy as np

from mapf_gym.adg._kernels import _location_buckets


@numba.njit(cache=True)
def _resolve(root, robot, rank, duration, pred, finish, state, stack):  # pragma: no cover
    """Finish of ``root`` and of the actions of its rank it waits for (depth first).

    An action waits for its robot's previous action and for its type-2 predecessor
    ``pred``; those of an earlier rank are known. Returns False on a cycle within the rank.
    """
    top = 0
    stack[0] = root
    state[root] = 1
    while top >= 0:
        q = stack[top]
        r = rank[q]
        own = q - 1 if q > 0 and robot[q - 1] == robot[q] else -1
        pending = False
        for d in (own, pred[q]):
            if d >= 0 and rank[d] == r and state[d] != 2:
                if state[d] == 1:
                    return False
                top += 1
                stack[top] = d
                state[d] = 1
                pending = True
                break
        if pending:
            continue
        best = finish[own] if own >= 0 else 0.0
        if pred[q] >= 0 and finish[pred[q]] > best:
            best = finish[pred[q]]
        finish[q] = best + duration[q]
        state[q] = 2
        top -= 1
    return True


@numba.njit(cache=True)
def chain_finish(
    num_locs, num_ranks, robot, start_loc, end_loc, rank, duration, first_rank, finish
):  # pragma: no cover - compiled
    """Heaviest chain of nominal durations ending at each action of rank ``>= first_rank``.

    The ADG's candidate type-2 predecessor of an arrival ``q`` is the last departure by
    another robot from ``q``'s end location at a time rank up to ``q``'s (departures
    bucketed by location, ordered by (rank, index)). Each finish is
    ``max(finish of the robot's previous action, finish of the predecessor) + duration``;
    within a rank the actions are resolved depth first (one visit each, where
    :func:`~mapf_gym.adg._kernels.dense_features` passes over a rank until nothing changes):
    the equations have one solution on an acyclic graph, so the floats are the same.

    Args:
        num_locs: number of location ids (every ``start_loc`` / ``end_loc`` is below it).
        num_ranks: number of time ranks (every ``rank`` is below it).
        robot: int [A], each action's robot (robot-major, each robot's actions in order).
        start_loc: int [A], the location each action departs from.
        end_loc: int [A], the location it arrives at.
        rank: int [A], time ranks of the actions' planned times.
        duration: float [A], each action's nominal duration, s.
        first_rank: the first rank to compute; the finishes of earlier actions are read.
        finish: float [A], s: in, the finishes of the actions of rank ``< first_rank`` and
            0 elsewhere; out, every finish.

    Returns:
        False when a rank kept changing (the dependencies have a cycle), else True.
    """
    rptr, order = _location_buckets(num_ranks, rank)
    ptr, pos = _location_buckets(num_locs, start_loc[order])
    dep = order[pos]  # departures per location, by (rank, index)
    dep_rank, dep_robot = rank[dep], robot[dep]  # contiguous per location
    pred = np.full(len(robot), -1, dtype=np.int64)
    for q in range(len(robot)):
        if rank[q] < first_rank:
            continue
        loc, j, r = end_loc[q], robot[q], rank[q]
        for e in range(ptr[loc], ptr[loc + 1]):
            if dep_rank[e] > r:
                break
            if dep_robot[e] != j:
                pred[q] = dep[e]
    state = np.zeros(len(robot), dtype=np.int8)  # 1: on the stack, 2: finish known
    stack = np.empty(len(robot), dtype=np.int64)
    for k in range(rptr[first_rank], rptr[num_ranks]):
        if state[order[k]] == 0 and not _resolve(order[k], robot, rank, duration, pred,
                                                 finish, state, stack):  # fmt: skip
            return False
    return True


def warm_up_chain() -> None:
    """Compile (or load from numba's cache) :func:`chain_finish` on a one-action plan."""
    one = np.zeros(1, dtype=np.int64)
    chain_finish(1, 1, one, one, one, one, np.zeros(1), 0, np.zeros(1))
