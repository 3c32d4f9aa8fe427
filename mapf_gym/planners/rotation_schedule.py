"""A standard-model plan turned into a rotation-model plan by keeping its passing orders.

Each robot follows its own cells in the standard plan's order, now with 90 degree turns in
place where its direction changes (one timestep each, as every rotation-model action). The
robots keep the standard plan's order of visits of every cell, as an Action Dependency Graph
does: a robot enters a cell only once every robot that visited it before (in the standard
plan) has left, and following a robot that leaves in the same step is allowed (``k = 0``).
Robots that moved round a cycle together in the standard plan (three or more, each into the
next one's cell) move round it together again once all of them face their way.

Deadlock-free for a valid standard plan: the robot whose next entry comes first in the
standard plan's time never waits for a later one, so some robot always makes progress. No
swap can appear: it would need two robots to pass two cells in opposite orders, which a
valid standard plan excludes. Same input, same plan (no random choice).

>>> import numpy as np
>>> nbr = np.array([[-1, 1, -1, -1], [-1, 2, -1, 0], [-1, -1, -1, 1]])  # three cells W-E
>>> [s.tolist() for s in schedule_rotation([np.array([0, 1, 2])], np.array([0]), nbr)]
[[0, 1, 5, 9]]
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np

from mapf_gym.errors import InvalidPlanError


def _visits(paths: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each robot's cells without repeats (concatenated, with offsets) and each visit's rank.

    A visit's rank is its place among the visits of its cell, by entry time in the plan.
    """
    runs, times = [], []
    for cells in paths:
        cells = np.asarray(cells, np.int64)
        keep = np.concatenate([[True], cells[1:] != cells[:-1]])
        runs.append(cells[keep])
        times.append(np.flatnonzero(keep))
    off = np.concatenate([[0], np.cumsum([len(r) for r in runs])]).astype(np.int64)
    cell = np.concatenate(runs)
    order = np.lexsort((np.concatenate(times), cell))
    first = np.concatenate([[True], cell[order][1:] != cell[order][:-1]])
    group = np.maximum.accumulate(np.where(first, np.arange(len(order)), 0))
    rank = np.empty(len(order), np.int64)
    rank[order] = np.arange(len(order)) - group
    return cell, off, rank


@nb.njit(cache=True)
def _actions(runs, off, heads, nbr, rank):  # pragma: no cover - compiled
    """Rotation states after each action (turns, forward moves) and each forward's rank."""
    total = 0
    for i in range(off.shape[0] - 1):
        total += 3 * (off[i + 1] - off[i])
    acts = np.empty(total, np.int64)
    act_rank = np.full(total, -1, np.int64)
    act_off = np.zeros(off.shape[0], np.int64)
    m = 0
    for i in range(off.shape[0] - 1):
        h = heads[i]
        for j in range(off[i], off[i + 1] - 1):
            a = runs[j]
            b = runs[j + 1]
            d = 0
            while nbr[a, d] != b:
                d += 1
            turn = (d - h) & 3
            if turn == 2:
                acts[m] = a * 4 + ((h + 1) & 3)
                m += 1
            if turn != 0:
                acts[m] = a * 4 + d
                m += 1
            h = d
            acts[m] = b * 4 + d
            act_rank[m] = rank[j + 1]
            m += 1
        act_off[i + 1] = m
    return acts[:m], act_off, act_rank[:m]


@nb.njit(cache=True)
def _moving(i, kind, target, occupant, memo, chain):  # pragma: no cover - compiled
    """Whether follower ``i`` moves: its cell's occupant moves, or they wait round a cycle.

    Walks the chain of followers (each waiting for the robot in the cell ahead) and gives
    every robot on it the same answer (``memo``: 1 moves, 2 waits, 3 on the chain now).
    """
    top = 0
    j = i
    while kind[j] == 2 and memo[j] == 0:
        memo[j] = 3  # on the chain
        chain[top] = j
        top += 1
        j = occupant[target[j]]
    if memo[j] == 3:  # a cycle of three or more moves round (two would swap: invalid)
        p = 0
        while chain[p] != j:
            p += 1
        result = 1 if top - p >= 3 else 2
    elif memo[j] != 0:
        result = memo[j]
    else:
        result = 1 if kind[j] == 1 else 2
    for k in range(top):
        memo[chain[k]] = result
    return result == 1


@nb.njit(cache=True)
def _simulate(acts, act_off, act_rank, start, num_cells):  # pragma: no cover - compiled
    """Timestep of every action (-1 if never: a stuck plan) and the number of timesteps."""
    n = start.shape[0]
    state = start.copy()
    nxt = act_off[:-1].copy()
    ended = np.zeros(num_cells, np.int64)
    occupant = np.full(num_cells, -1, np.int64)
    for i in range(n):
        occupant[state[i] >> 2] = i
    when = np.full(acts.shape[0], -1, np.int64)
    kind = np.zeros(n, np.int64)  # 0 idle or waiting, 1 drives, 2 follows, 3 turns
    target = np.zeros(n, np.int64)
    memo = np.zeros(n, np.int64)
    chain = np.zeros(n, np.int64)
    left = acts.shape[0]
    t = 0
    while left > 0:
        acted = 0
        for i in range(n):
            kind[i] = 0
            memo[i] = 0
            k = nxt[i]
            if k == act_off[i + 1]:
                continue
            c = acts[k] >> 2
            if c == state[i] >> 2:
                kind[i] = 3
                continue
            target[i] = c
            gap = act_rank[k] - ended[c]
            if gap == 0:
                kind[i] = 1
            elif gap == 1 and occupant[c] >= 0:
                kind[i] = 2
        for i in range(n):
            if kind[i] == 2 and not _moving(i, kind, target, occupant, memo, chain):
                kind[i] = 0
        for i in range(n):  # leave first: in a cycle each enters a cell left in this step
            if kind[i] == 1 or kind[i] == 2:
                here = state[i] >> 2
                ended[here] += 1
                if occupant[here] == i:
                    occupant[here] = -1
        for i in range(n):
            if kind[i] != 0:
                k = nxt[i]
                state[i] = acts[k]
                when[k] = t + 1
                nxt[i] = k + 1
                left -= 1
                acted += 1
                if kind[i] != 3:
                    occupant[state[i] >> 2] = i
        if acted == 0:
            break
        t += 1
    return when, t


def schedule_rotation(
    paths: Sequence[np.ndarray], headings: np.ndarray, nbr: np.ndarray
) -> list[np.ndarray]:
    """Rotation-model states per timestep (``cell * 4 + heading``) of each robot.

    Args:
        paths: each robot's flat cells per timestep in a valid standard-model plan.
        headings: each robot's start heading (0 N, 1 E, 2 S, 3 W).
        nbr: ``[cells, 4]`` neighbour table indexed by heading (-1 for none).

    Returns:
        One int64 array of states per robot, from time 0 to its arrival at its goal.

    Raises:
        InvalidPlanError: if the robots stop before all arrive (only for an invalid plan).
    """
    nbr = np.ascontiguousarray(nbr, np.int64)
    runs, off, rank = _visits(paths)
    heads = np.asarray(headings, np.int64)
    acts, act_off, act_rank = _actions(runs, off, heads, nbr, rank)
    start = runs[off[:-1]] * 4 + heads
    when, steps = _simulate(acts, act_off, act_rank, start, len(nbr))
    if (when < 0).any():
        k = int(np.argmax(when < 0))
        robot = int(np.searchsorted(act_off, k, side="right") - 1)
        raise InvalidPlanError(
            [f"rotation schedule stuck at timestep {steps}: robot {robot} waits for ever "
             "(the standard plan is not valid)"]
        )  # fmt: skip
    out = []
    for i in range(len(start)):
        t = when[act_off[i] : act_off[i + 1]]
        values = np.concatenate([[start[i]], acts[act_off[i] : act_off[i + 1]]])
        lengths = np.diff(np.concatenate([[0], t, [t[-1] + 1 if len(t) else 1]]))
        out.append(np.repeat(values, lengths))
    return out
