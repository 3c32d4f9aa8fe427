"""Compiled (numba) kernels of the switchable passing orders (:mod:`mapf_gym.adg.passing`).

* :func:`isolated_pairs`: which consecutive visits of a location become switchable pairs.
* :func:`reaches`: the incremental cycle check. Reversing a pair adds one dependency
  ``second's departure -> first's arrival``; it closes a cycle exactly when the first's
  arrival already reaches the second's departure. The search walks robot chains from the
  earliest action reached per robot (each action is scanned once per query) and never
  past the planned time ``bound``: every dependency except reversed ones goes forward in
  planned time, so beyond the latest source of a reversed one nothing can lead back.
* :func:`mark_bidirectional`: the BTPG marking of Su, Veerapaneni and Li (AAAI 2024).

The re-optimisation's kernels are in :mod:`mapf_gym.adg.reorder_kernels` (predictions,
pair gains) and :mod:`mapf_gym.adg.group_kernels` (group cycle checks).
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
