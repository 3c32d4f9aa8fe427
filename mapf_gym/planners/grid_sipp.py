"""Safe-interval path planning (SIPP, Phillips & Likhachev 2011) for the grid models.

The second low level of :class:`~mapf_gym.planners.search.GridSolver` (option
``low_level="sipp"``), reading the same :class:`~mapf_gym.planners.constraints.ConstraintTable`
as the space-time A*. A search node is a state (cell, or ``cell * 4 + heading``) inside one
*safe interval* of its cell: a maximal run of timesteps ``[lo, hi]`` in which the cell is
free of hard vertex entries (reservations, k-inflated or not, CBS vertex ranges, parks and
"never again" constraints, and the start rule: other robots' starts over ``[0, k]``). Waiting
inside an interval is free of branching, so a robot that must wait 200 steps costs one node,
not 200 layers of the time-expanded graph. Intervals are built lazily, the first time the
search touches a cell, by one scan of the cell's column of the table between the table's
bounds on that cell's entries (``_Layer.first_t`` / ``last_t``).

Properties (the same as the space-time A*, which the tests check on random constraint sets):

* **optimal**: each (state, interval) keeps its earliest arrival (then fewest soft
  conflicts); an earlier arrival dominates a later one because the robot can wait until the
  later one, so the first goal node popped has the least arrival time. Moves wait for
  forbidden edges (``edge`` entries) by trying each later departure inside the interval. The
  heuristic is the space-time A*'s (BFS distance raised to ``goal_last + 1``), consistent, so
  a node is expanded again only when a strictly better arrival reaches it later.
* **goal rule**: the robot finishes in the goal cell's last, unbounded interval at
  ``max(arrival, goal_last + 1)`` (it may have to wait out a finish-after constraint).
* **tie-breaking**: among equal ``f``, fewest soft conflicts (the conflict-avoidance table,
  counted along the path, waits included, as the A* counts them), then least BFS distance to
  the goal. Unlike the A*, SIPP does not split intervals on soft entries, so among paths of
  the least cost it prefers few conflicts greedily, not provably fewest: paths may differ
  from the A*'s, their cost never does.
* **bounded**: ``budget`` expansions, and the deadline / Ctrl-C polled every 1024 expansions
  (:mod:`mapf_gym.planners.stop`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.planners.constraints import ConstraintTable
from mapf_gym.planners.heap import heap_pop, heap_push
from mapf_gym.planners.stop import POLL_MASK, stop_requested

#: Interval end meaning "forever" (the park time of a cell nobody parks on, minus one).
OPEN_END = np.int64(2**40 - 1)
_SOFT_CAP = 32000
_TMASK = (1 << 21) - 1


#: Names of the grid low levels (``GridSolver(low_level=...)``).
LOW_LEVELS = ("auto", "astar", "sipp")


def check_low_level(name: str) -> str:
    """``name`` if it is one of :data:`LOW_LEVELS`, else a :class:`ConfigError`."""
    if name not in LOW_LEVELS:
        raise ConfigError(f"unknown low level {name!r}; expected one of {LOW_LEVELS}")
    return name


def choose_low_level(low_level: str, table: ConstraintTable, headings: int, k: int) -> str:
    """The kernel a call runs: ``low_level`` itself, or for ``"auto"`` the faster one.

    ``"auto"`` picks SIPP when the table holds reserved paths (PP, PBS, LNS repairs), and on
    the rotation model (``headings == 4``) and for ``k > 0`` when it has any hard entry; the
    A* for the remaining calls: tables without hard entries (a robot alone: both expand the
    same nodes and the A*'s steps are cheaper) and CBS on the standard model with ``k = 0``,
    where the A*'s exact fewest-soft-conflicts tie-breaking keeps the constraint tree smaller
    (SIPP's is greedy). That is what ``benchmarks/low_level.py`` measured (README "Planners").
    """
    if low_level != "auto":
        return low_level
    if table.num_reserved > 0:
        return "sipp"
    empty = table.hard.used == 0 and table.finish_after < 0
    return "sipp" if (headings == 4 or k > 0) and not empty else "astar"


@nb.njit(cache=True)
def _grow(a, n):
    """A copy of ``a`` with room for at least ``n`` entries (doubling)."""
    out = np.empty(max(n, 2 * a.shape[0]), a.dtype)
    out[: a.shape[0]] = a
    return out


@nb.njit(cache=True)
def _blocked(c, t, occ, t_used, park, start_owner, agent, k):
    """Whether cell ``c`` is hard-blocked at time ``t`` for robot ``agent``."""
    if t >= park[c]:
        return True
    if t <= k and start_owner[c] >= 0 and start_owner[c] != agent:
        return True
    return t < t_used and occ[t, c] > 0


@nb.njit(cache=True)
def _scan_intervals(c, occ, t_used, span, park, start_owner, agent, k, ivs, n):
    """Write cell ``c``'s safe intervals into rows ``n, n + 1, ...`` of ``ivs`` (lo, hi).

    Only times in ``[span[0][c], span[1][c]]`` (the table's bounds on the cell's entries,
    widened to ``[0, k]`` on another robot's start) are read; the cell is free outside them
    until ``park[c]``. Returns the new row count, or ``-1`` when ``ivs`` has too little room
    (the caller grows it and scans again). Intervals are sorted and disjoint; the last ends
    at ``park[c] - 1`` (:data:`OPEN_END` when nobody parks there).
    """
    lo_s, hi_s = span[0][c], min(span[1][c], t_used - 1)
    if start_owner[c] >= 0 and start_owner[c] != agent:
        lo_s, hi_s = 0, max(hi_s, k)
    end = park[c]
    t = 0
    while t < end:
        while t < end and lo_s <= t <= hi_s and _blocked(c, t, occ, t_used, park, start_owner,
                                                         agent, k):  # fmt: skip
            t += 1
        if t >= end:
            break
        lo = t
        while t < end:
            if t < lo_s:
                t = lo_s
            elif t > hi_s:
                t = end
            elif _blocked(c, t, occ, t_used, park, start_owner, agent, k):
                break
            else:
                t += 1
        t = min(t, end)
        if n >= ivs.shape[0]:
            return -1
        ivs[n, 0] = lo
        ivs[n, 1] = t - 1
        n += 1
    return n


@nb.njit(cache=True)
def _soft_wait(c, t0, t1, socc, spark):
    """Soft conflicts of standing in cell ``c`` at every time in ``[t0, t1]``."""
    total = 0
    t_soft = socc.shape[0]
    for t in range(t0, t1 + 1):
        if t < t_soft:
            total += socc[t, c]
        if t >= spark[c]:
            total += 1
    return total


@nb.njit(cache=True)
def _first_arrival(a, a_hi, c, d, edge):
    """Earliest arrival in ``[a, a_hi]`` whose move ``c -> d`` (leaving at ``a - 1``) is allowed.

    Returns ``-1`` if every one is forbidden.
    """
    t_edge = edge.shape[0]
    while a <= a_hi:
        if a - 1 >= t_edge or edge[a - 1, c, d] == 0:
            return a
        a += 1
    return -1


# column layout of the kernel's 2-D scratch arrays
_LO, _HI, _CELL = 0, 1, 2  # intervals: first and last safe timestep, cell
_BT, _BC, _OPEN = 0, 1, 2  # keys (interval * nh + heading): best arrival, its conflicts, node
_ST, _KEY, _T, _CONF, _PAR = 0, 1, 2, 3, 4  # nodes: state, key, arrival, conflicts, parent


@nb.njit(cache=True)
def _grow_rows(a, n):
    """A copy of the 2-D ``a`` with room for at least ``n`` rows (doubling); new rows -1."""
    out = np.full((max(n, 2 * a.shape[0]), a.shape[1]), -1, a.dtype)
    out[: a.shape[0]] = a
    return out


@nb.njit(cache=True)
def _add_cell(c, ivs, keys, n_iv, nh, occ, t_used, span, park, start_owner, agent, k):
    """Append cell ``c``'s safe intervals (rows of ``ivs``) and reset their keys.

    Returns ``(ivs, keys, new interval count)`` (the arrays may have been grown).
    """
    while True:
        m = _scan_intervals(c, occ, t_used, span, park, start_owner, agent, k, ivs, n_iv)
        if m >= 0:
            break
        ivs = _grow_rows(ivs, ivs.shape[0] + 1)
    ivs[n_iv:m, _CELL] = c
    if keys.shape[0] < m * nh:
        keys = _grow_rows(keys, m * nh)
    keys[n_iv * nh : m * nh, _BT] = -1
    return ivs, keys, m


@nb.njit(cache=True, inline="always")
def _push(nodes, n_nodes, hkey, hnode, size, s, key, t, conf, par, f, keys, h):
    """Add node ``n_nodes`` and queue it (the caller made room: :func:`_room`).

    Queue order: least ``f``, then fewest soft conflicts, then least BFS distance ``h`` (the
    A*'s "deepest first"; also while ``f`` is held up by ``goal_last``, when every node
    ties and ordering by arrival time would flood the map).
    """
    nodes[n_nodes, _ST] = s
    nodes[n_nodes, _KEY] = key
    nodes[n_nodes, _T] = t
    nodes[n_nodes, _CONF] = conf
    nodes[n_nodes, _PAR] = par
    keys[key, _BT] = t
    keys[key, _BC] = conf
    keys[key, _OPEN] = n_nodes
    heap_push(hkey, hnode, size, (f << 42) | (conf << 21) | min(h, _TMASK), n_nodes)


@nb.njit(cache=True)
def _room(nodes, hkey, hnode, n_nodes, size):
    """The node and heap arrays with room for two more entries (grown copies if needed)."""
    if n_nodes + 2 > nodes.shape[0]:
        nodes = _grow_rows(nodes, n_nodes + 2)
    if size + 2 > hkey.shape[0]:
        hkey = _grow(hkey, size + 2)
        hnode = _grow(hnode, size + 2)
    return nodes, hkey, hnode


@nb.njit(cache=True, inline="always")
def _better(keys, key, t, conf):
    """Whether arrival ``t`` with ``conf`` soft conflicts beats the best one of ``key``."""
    best = keys[key, _BT]
    return best < 0 or t < best or (t == best and conf < keys[key, _BC])


@nb.njit(cache=True)
def _move_conf(conf, c, c2, d, t, a, socc, sedge, spark):
    """Soft conflicts after waiting in ``c`` over ``[t + 1, a - 1]``, then moving to ``c2``.

    The move (direction ``d``, ``-1`` for a turn in place) arrives at time ``a``.
    """
    conf += _soft_wait(c, t + 1, a - 1, socc, spark) + _soft_wait(c2, a, a, socc, spark)
    if d >= 0 and a - 1 < sedge.shape[0]:
        conf += sedge[a - 1, c, d]
    return min(conf, _SOFT_CAP)


@nb.njit(cache=True)
def sipp_kernel(
    start, goal, nh, nbr, hdist, occ, edge, park, t_used, span, socc, sedge, spark, use_soft,
    goal_last, budget, start_owner, agent, k, max_g, deadline, cell_gen, cell_first, gen,
):  # fmt: skip
    """SIPP search. Returns ``(code, states, expanded)``: code 0 found, 1 infeasible, 2 stop.

    Arguments are those of the space-time A*
    (:func:`mapf_gym.planners.grid_astar.astar_kernel`) plus
    ``t_used`` (rows of ``occ`` in use), ``span`` (the table's per-cell ``(first_t,
    last_t)`` entry bounds) and the per-cell scratch arrays ``cell_gen`` and
    ``cell_first`` (a cell's first interval row, valid when ``cell_gen[c] == gen``), reused
    across calls. Code 2 when ``budget`` expansions are exceeded, or on Ctrl-C / ``deadline``
    (ns).
    """
    empty_path = np.empty(0, np.int64)
    h0 = max(np.int64(hdist[start]), goal_last + 1)
    if hdist[start] >= 1 << 30 or h0 > max_g:
        return 1, empty_path, 0
    ivs = np.full((256, 3), -1, np.int64)
    keys = np.full((256 * nh, 3), -1, np.int64)
    nodes = np.empty((1024, 5), np.int64)
    hkey = np.empty(1024, np.int64)
    hnode = np.empty(1024, np.int64)
    c0 = start // nh
    ivs, keys, n_iv = _add_cell(
        c0, ivs, keys, 0, nh, occ, t_used, span, park, start_owner, agent, k
    )
    cell_gen[c0] = gen
    cell_first[c0] = 0
    if n_iv == 0 or ivs[0, _LO] != 0:
        return 1, empty_path, 0  # the start cell is blocked at time 0
    _push(nodes, 0, hkey, hnode, 0, start, start % nh, 0, 0, -1, h0, keys, np.int64(hdist[start]))
    n_nodes, size, expanded = 1, 1, 0
    dirs = np.empty(4, np.int64)
    while size > 0:
        n = heap_pop(hkey, hnode, size)
        size -= 1
        key = nodes[n, _KEY]
        if keys[key, _OPEN] != n:
            continue  # stale: a better arrival replaced it, or it was expanded
        keys[key, _OPEN] = -2
        expanded += 1
        if expanded > budget or ((expanded & POLL_MASK) == 0 and stop_requested(deadline)):
            return 2, empty_path, expanded
        s, t, conf = nodes[n, _ST], nodes[n, _T], nodes[n, _CONF]
        iv = key // nh
        c, hi = ivs[iv, _CELL], ivs[iv, _HI]
        if c == goal and hi >= OPEN_END:
            return 0, _trace(n, nodes, max(t, goal_last + 1)), expanded
        if n_nodes + 2 > nodes.shape[0] or size + 2 > hkey.shape[0]:  # room for two turns
            nodes, hkey, hnode = _room(nodes, hkey, hnode, n_nodes, size)
        nd = 0
        if nh == 1:
            for d in range(4):
                if nbr[c, d] >= 0:
                    dirs[nd] = d
                    nd += 1
        else:
            h = s % 4
            for turn in (1, 3):  # turns stay in the interval
                s2 = c * 4 + (h + turn) % 4
                key2 = iv * 4 + (h + turn) % 4
                f2 = t + 1 + max(np.int64(hdist[s2]), goal_last - t)
                if t + 1 > hi or hdist[s2] >= 1 << 30 or f2 > max_g:
                    continue
                conf2 = _move_conf(conf, c, c, -1, t, t + 1, socc, sedge, spark) if use_soft else 0
                if _better(keys, key2, t + 1, conf2):
                    _push(nodes, n_nodes, hkey, hnode, size, s2, key2, t + 1, conf2, n, f2, keys,
                          hdist[s2])  # fmt: skip
                    n_nodes += 1
                    size += 1
            if nbr[c, h] >= 0:
                dirs[0] = h
                nd = 1
        for j in range(nd):
            d = dirs[j]
            c2 = nbr[c, d]
            s2 = c2 * nh + (d if nh == 4 else 0)
            if hdist[s2] >= 1 << 30:
                continue
            if cell_gen[c2] != gen:
                cell_gen[c2] = gen
                cell_first[c2] = n_iv
                ivs, keys, n_iv = _add_cell(c2, ivs, keys, n_iv, nh, occ, t_used, span, park,
                                            start_owner, agent, k)  # fmt: skip
            for iv2 in range(cell_first[c2], n_iv):
                if ivs[iv2, _CELL] != c2 or ivs[iv2, _LO] > hi + 1:
                    break
                if ivs[iv2, _HI] < t + 1:
                    continue
                a = _first_arrival(max(t + 1, ivs[iv2, _LO]), min(hi + 1, ivs[iv2, _HI]), c, d,
                                   edge)  # fmt: skip
                f2 = a + max(np.int64(hdist[s2]), goal_last + 1 - a)
                if a < 0 or f2 > max_g:
                    continue
                key2 = iv2 * nh + s2 % nh
                conf2 = _move_conf(conf, c, c2, d, t, a, socc, sedge, spark) if use_soft else 0
                if _better(keys, key2, a, conf2):
                    if n_nodes == nodes.shape[0] or size == hkey.shape[0]:
                        nodes, hkey, hnode = _room(nodes, hkey, hnode, n_nodes, size)
                    _push(nodes, n_nodes, hkey, hnode, size, s2, key2, a, conf2, n, f2, keys,
                          hdist[s2])  # fmt: skip
                    n_nodes += 1
                    size += 1
    return 1, empty_path, expanded


@nb.njit(cache=True)
def _trace(n, nodes, finish):
    """The state at every time ``0..finish`` of the path ending at node ``n``.

    Between two nodes the robot waits in the earlier node's state (a move arrives at the
    later node's time); after the goal node it waits at the goal until ``finish``.
    """
    out = np.empty(finish + 1, np.int64)
    end = finish
    while n >= 0:
        a = nodes[n, _T]
        out[a : end + 1] = nodes[n, _ST]
        end = a - 1
        n = nodes[n, _PAR]
    return out
