"""Numba kernels for the ADG features (longest chains, conflict pairs, dense counts).

Both loop over every action or visit once; in pure Python they take about a second for a
1000-robot plan, compiled a few milliseconds (``benchmarks/adg_build.py`` prints the figures).
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def longest_chains(order, duration, robot, in_ptr, in_src):  # pragma: no cover - compiled
    """Longest dependency chain ending at each action.

    Args:
        order: int [A], a topological order of the actions.
        duration: float [A], the weight of each action.
        robot: int [A], robot of each action (type-1 predecessor of g is g-1 of the same robot).
        in_ptr: int [A+1], type-2 predecessors of g are in_src[in_ptr[g]:in_ptr[g+1]].
        in_src: int [E2].

    Returns:
        (finish [A] float: total weight of the heaviest chain ending with the action,
        hops [A] int: number of actions of the longest chain, by count, ending with it).
    """
    a = len(order)
    finish = np.zeros(a)
    hops = np.zeros(a, dtype=np.int64)
    for k in range(a):
        g = order[k]
        best = 0.0
        most = 0
        if g > 0 and robot[g - 1] == robot[g]:
            best = finish[g - 1]
            most = hops[g - 1]
        for e in range(in_ptr[g], in_ptr[g + 1]):
            s = in_src[e]
            if finish[s] > best:
                best = finish[s]
            if hops[s] > most:
                most = hops[s]
        finish[g] = best + duration[g]
        hops[g] = most + 1
    return finish, hops


@numba.njit(cache=True)
def conflict_pair_count(
    n, d_loc, d_robot, d_time, r_loc, r_robot, r_time
):  # pragma: no cover - compiled
    """Count robot pairs joined by the full type-2 rule at some location.

    A pair ``{i, j}`` counts when ``i`` departs a location no later than ``j`` arrives
    there, or the other way round. Bitsets of ``n`` bits per robot.

    Args:
        n: number of robots.
        d_loc: per (location, robot) with a departure, sorted by (location, time): location.
        d_robot: its robot.
        d_time: its earliest departure time.
        r_loc: per (location, robot) with an arrival, sorted by (location, time): location.
        r_robot: its robot.
        r_time: its latest arrival time.

    Returns:
        The number of unordered pairs.
    """
    words = (n + 63) // 64
    rows = np.zeros((n, words), dtype=np.uint64)
    cur = np.zeros(words, dtype=np.uint64)
    nd, nr = len(d_loc), len(r_loc)
    i = 0
    k = 0
    while k < nr:
        loc = r_loc[k]
        while i < nd and d_loc[i] < loc:
            i += 1
        cur[:] = 0
        while k < nr and r_loc[k] == loc:
            while i < nd and d_loc[i] == loc and d_time[i] <= r_time[k]:
                cur[d_robot[i] // 64] |= np.uint64(1) << np.uint64(d_robot[i] % 64)
                i += 1
            row = rows[r_robot[k]]
            for w in range(words):
                row[w] |= cur[w]
            k += 1
    return _symmetric_pairs(rows, n)


@numba.njit(cache=True)
def _symmetric_pairs(rows, n):  # pragma: no cover - compiled
    """Unordered pairs ``{a, b}`` with bit ``a`` set in row ``b`` or bit ``b`` in row ``a``."""
    count = 0
    for a in range(n):
        for b in range(a + 1, n):
            ab = (rows[b, a // 64] >> np.uint64(a % 64)) & np.uint64(1)
            ba = (rows[a, b // 64] >> np.uint64(b % 64)) & np.uint64(1)
            if ab | ba:
                count += 1
    return count


@numba.njit(cache=True)
def _location_buckets(num_locs, loc):  # pragma: no cover - compiled
    """Actions grouped by location (counting sort, stable): ``(ptr [L+1], actions [A])``."""
    a = len(loc)
    ptr = np.zeros(num_locs + 1, dtype=np.int64)
    for g in range(a):
        ptr[loc[g] + 1] += 1
    for c in range(num_locs):
        ptr[c + 1] += ptr[c]
    fill = ptr[:-1].copy()
    out = np.empty(a, dtype=np.int64)
    for g in range(a):
        out[fill[loc[g]]] = g
        fill[loc[g]] += 1
    return ptr, out


@numba.njit(cache=True)
def dense_features(
    n, num_locs, num_ranks, robot, start_loc, end_loc, rank, duration
):  # pragma: no cover - compiled
    """Dense type-2 pair count, conflict pairs and nominal chain finishes, without an ADG.

    Departures are bucketed by location and, within one, by (time rank, index) (counting
    sorts, no comparison sort). Each arrival ``q`` (every action arrives at its end location)
    scans the departures of its location up to its rank:

    * dense pairs: every departure by another robot no later than ``q``, and the robot pairs
      they join (bitsets);
    * the ADG's candidate type-2 predecessor of ``q``: the last of them. The heaviest chain
      of nominal durations ending at each action then follows rank by rank from its own
      previous action and that predecessor: the values of :func:`longest_chains` on the
      built ADG (every other dense predecessor reaches the candidate, see
      :mod:`mapf_gym.adg.build`, and durations are non-negative). The actions of one rank
      are passed over until nothing changes (a train of robots moving together at one time
      needs a few passes); earlier ranks are final by then.

    Used by :class:`~mapf_gym.adg.incremental.IncrementalFeatures` on every planner
    iteration.

    Args:
        n: number of robots.
        num_locs: number of location ids (every ``start_loc`` / ``end_loc`` is below it).
        num_ranks: number of time ranks (every ``rank`` is below it).
        robot: int [A], each action's robot (robot-major, each robot's actions in order).
        start_loc: int [A], the location each action departs from.
        end_loc: int [A], the location it arrives at.
        rank: int [A], time ranks of the actions' planned times.
        duration: float [A], each action's nominal duration, s.

    Returns:
        (dense pairs between different robots, unordered robot pairs they join, finish [A]
        float, converged: False when a rank kept changing, i.e. the dependencies have a
        cycle).
    """
    a = len(robot)
    rptr, order = _location_buckets(num_ranks, rank)
    ptr, pos = _location_buckets(num_locs, start_loc[order])
    dep = order[pos]  # departures per location, by (rank, index)
    dep_rank, dep_robot = rank[dep], robot[dep]  # contiguous per location
    words = (n + 63) // 64
    rows = np.zeros((n, words), dtype=np.uint64)
    pred = np.full(a, -1, dtype=np.int64)
    dense = 0
    for q in range(a):
        loc, j, r = end_loc[q], robot[q], rank[q]
        for e in range(ptr[loc], ptr[loc + 1]):
            if dep_rank[e] > r:
                break
            i = dep_robot[e]
            if i != j:
                dense += 1
                pred[q] = dep[e]
                rows[j, i // 64] |= np.uint64(1) << np.uint64(i % 64)
    count = _symmetric_pairs(rows, n)
    finish = np.zeros(a)
    for r in range(num_ranks):
        lo, hi = rptr[r], rptr[r + 1]
        passes = 0
        changed = True
        while changed:
            passes += 1
            if passes > hi - lo + 1:
                return dense, count, finish, False
            changed = False
            for k in range(lo, hi):
                q = order[k]
                best = 0.0
                if q > 0 and robot[q - 1] == robot[q]:
                    best = finish[q - 1]
                p = pred[q]
                if p >= 0 and finish[p] > best:
                    best = finish[p]
                f = best + duration[q]
                if f != finish[q]:
                    finish[q] = f
                    changed = True
    return dense, count, finish, True
