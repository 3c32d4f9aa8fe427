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
    """Compile (or load from numba's cache) this module's kernels on a one-robot plan."""
    one, f = np.zeros(1, dtype=np.int64), np.zeros(1)
    chain_finish(1, 1, one, one, one, one, f, 0, np.zeros(1))
    path_actions(one, one, f, one, one, one + 1, np.zeros((1, 2), np.int64), 1, 1, 1.0,
                 True, 1.0, 1.0)  # fmt: skip
    first_change(one, one, f, one, one, f)
    reuse_prefix(f, one, one, np.zeros(2, np.int64), f, np.zeros(2, np.int64), 0.0, f.copy())


@numba.njit(cache=True)
def _step_heading(dx, dy):  # pragma: no cover - compiled
    """Heading of a unit step, as :func:`~mapf_gym.aliases.step_headings`."""
    if dy < 0:
        return 0
    if dx > 0:
        return 1
    if dy > 0:
        return 2
    return 3


@numba.njit(cache=True)
def path_actions(
    x, y, times, heads, firsts, lengths, starts, width, height, size, split, turn_time, speed
):  # pragma: no cover - compiled
    """The actions of some robots' paths, as :func:`~mapf_gym.adg.actions.plan_actions`.

    Only what :class:`~mapf_gym.adg.incremental.IncrementalFeatures` keeps: per action its
    start and end location, planned time and nominal duration (s; a quarter turn
    ``turn_time``, a move its length over ``speed``), and per robot its cost, moves,
    quarter turns and planned waiting. Same floats as the vectorised conversion (same
    operations in the same order).

    Args:
        x: int [W], every robot's waypoints concatenated: cell column.
        y: int [W], cell row.
        times: float [W], planned time.
        heads: int [W], heading (-1 where the path gives none; each robot's first is known).
        firsts: int [N], each robot's first waypoint.
        lengths: int [N], each robot's waypoint count.
        starts: int [N, 2], each robot's start cell.
        width: grid width, cells.
        height: grid height, cells.
        size: cell size, m.
        split: split each move at the edge midpoint into two half-cell actions.
        turn_time: duration of a quarter turn, s.
        speed: cruising speed, m/s.

    Returns:
        (ok: False when the input needs the full conversion's checks, offsets [N+1],
        start_loc [A], end_loc [A], planned time [A], duration [A], costs [N], moves [N],
        quarter turns [N], waiting [N]).
    """
    n = len(firsts)
    cap = 0
    for r in range(n):
        cap += 4 * lengths[r]
    s_loc = np.empty(cap, dtype=np.int64)
    e_loc = np.empty(cap, dtype=np.int64)
    t_act = np.empty(cap)
    dur = np.empty(cap)
    offsets = np.zeros(n + 1, dtype=np.int64)
    costs, waits = np.zeros(n), np.zeros(n)
    moves, turns = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    base_h, base_v = width * height, width * height + height * (width - 1)
    a = 0
    for r in range(n):
        f, m = firsts[r], lengths[r]
        if m < 1 or heads[f] < 0 or x[f] != starts[r, 0] or y[f] != starts[r, 1]:
            return False, offsets, s_loc, e_loc, t_act, dur, costs, moves, turns, waits
        last = f + m - 1
        cost = 0.0
        for k in range(last - 1, f - 1, -1):  # RobotPath.cost: last arrival at the end cell
            if x[k] != x[last] or y[k] != y[last]:
                cost = times[k + 1]
                break
        costs[r] = cost
        h = heads[f]
        for k in range(f, last + 1):
            if not (0 <= x[k] < width and 0 <= y[k] < height and -1 <= heads[k] <= 3):
                return False, offsets, s_loc, e_loc, t_act, dur, costs, moves, turns, waits
        for k in range(f, last):
            dx, dy = x[k + 1] - x[k], y[k + 1] - y[k]
            is_move = abs(dx) + abs(dy) == 1
            if abs(dx) + abs(dy) > 1 or times[k + 1] <= times[k]:
                return False, offsets, s_loc, e_loc, t_act, dur, costs, moves, turns, waits
            after = _step_heading(dx, dy) if is_move else heads[k + 1]
            if after < 0:
                after = h
            diff = (after - h) % 4
            n_turn = 2 if diff == 2 else (1 if diff != 0 else 0)
            cell0 = y[k] * width + x[k]
            for _ in range(n_turn):
                s_loc[a], e_loc[a], t_act[a], dur[a] = cell0, cell0, times[k], turn_time
                a += 1
            turns[r] += n_turn
            if is_move:
                moves[r] += 1
                a = _move(a, x[k], y[k], x[k + 1], y[k + 1], times[k], width, base_h, base_v,
                          size, split, speed, s_loc, e_loc, t_act, dur)  # fmt: skip
            elif diff == 0 and times[k + 1] <= cost:
                waits[r] += times[k + 1] - times[k]
            h = after
        offsets[r + 1] = a
    return True, offsets, s_loc[:a], e_loc[:a], t_act[:a], dur[:a], costs, moves, turns, waits


@numba.njit(cache=True)
def _move(
    a, x0, y0, x1, y1, t, width, base_h, base_v, size, split, speed, s_loc, e_loc, t_act, dur
):  # pragma: no cover - compiled
    """Write one move (two halves when ``split``) at index ``a``; returns the next index."""
    cell0, cell1 = y0 * width + x0, y1 * width + x1
    if not split:
        ddx = (x1 + 0.5) * size - (x0 + 0.5) * size
        ddy = (y1 + 0.5) * size - (y0 + 0.5) * size
        s_loc[a], e_loc[a], t_act[a] = cell0, cell1, t
        dur[a] = np.sqrt(ddx * ddx + ddy * ddy) / speed
        return a + 1
    mx, my = min(x0, x1), min(y0, y1)
    mid = base_h + my * (width - 1) + mx if y0 == y1 else base_v + my * width + mx
    pmx, pmy = ((x0 + x1) * 0.5 + 0.5) * size, ((y0 + y1) * 0.5 + 0.5) * size
    p0x, p0y, p1x, p1y = (x0 + 0.5) * size, (y0 + 0.5) * size, (x1 + 0.5) * size, (y1 + 0.5) * size
    s_loc[a], e_loc[a], t_act[a] = cell0, mid, t
    dur[a] = np.sqrt((pmx - p0x) * (pmx - p0x) + (pmy - p0y) * (pmy - p0y)) / speed
    s_loc[a + 1], e_loc[a + 1], t_act[a + 1] = mid, cell1, t
    dur[a + 1] = np.sqrt((p1x - pmx) * (p1x - pmx) + (p1y - pmy) * (p1y - pmy)) / speed
    return a + 2


@numba.njit(cache=True)
def first_change(old_start, old_end, old_time, new_start, new_end, new_time):  # pragma: no cover
    """Earliest planned time from which two action sequences of one robot may differ.

    The actions before the first index where start location, end location or planned time
    differ are the same (the duration follows from the locations); every later action of
    either sequence starts no earlier than the returned time (``inf``: none differs).
    """
    m = min(len(old_time), len(new_time))
    d = m
    for k in range(m):
        if old_start[k] != new_start[k] or old_end[k] != new_end[k] or old_time[k] != new_time[k]:
            d = k
            break
    out = np.inf
    if d < len(old_time):
        out = old_time[d]
    if d < len(new_time) and new_time[d] < out:
        out = new_time[d]
    return out


@numba.njit(cache=True)
def reuse_prefix(times, rank, robot, off, old_finish, old_off, t0, finish):  # pragma: no cover
    """Copy the finishes of the actions planned before ``t0`` from the last evaluation.

    Args:
        times: float [A], planned times, robot-major.
        rank: int [A], their time ranks.
        robot: int [A], each action's robot.
        off: int [N+1], each robot's first action now.
        old_finish: float [A'], the finishes of the last evaluation, s.
        old_off: int [N+1], each robot's first action then.
        t0: the earliest planned time at which an action changed.
        finish: float [A], out: the reused finishes (others left as they are).

    Returns:
        (the smallest rank of an action planned at or after ``t0``, or ``num_ranks`` -
        here ``rank.max() + 1`` - when there is none; the number of finishes reused).
    """
    first = rank.max() + 1 if len(rank) else 0
    kept = 0
    for q in range(len(times)):
        if times[q] >= t0:
            if rank[q] < first:
                first = rank[q]
        else:
            r = robot[q]
            finish[q] = old_finish[old_off[r] + q - off[r]]
            kept += 1
    return first, kept
