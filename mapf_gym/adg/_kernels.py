"""Numba kernels for the ADG features (longest chains, conflict pairs).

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
    count = 0
    for a in range(n):
        for b in range(a + 1, n):
            ab = (rows[b, a // 64] >> np.uint64(a % 64)) & np.uint64(1)
            ba = (rows[a, b // 64] >> np.uint64(b % 64)) & np.uint64(1)
            if ab | ba:
                count += 1
    return count
