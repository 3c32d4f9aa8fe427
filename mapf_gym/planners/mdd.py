"""Multi-valued decision diagrams (MDDs) over a time-expanded state graph.

An MDD of cost ``C`` for one robot holds, per timestep ``t = 0..C``, every state the robot
can occupy at ``t`` on *some* path of ``C`` timesteps from its start to its goal that obeys
its constraints (when ``C`` is the least cost, these are exactly the least-cost paths;
Sharon et al. 2013; used by ICBS, Boyarski et al. 2015, to classify conflicts).
A path's cost is the time it reaches its goal for the last time; it then stays at its goal
for ever.

The state graph is given as arrays, so the same code serves the standard model (a state is a
cell) and the rotation model (a state is a ``(cell, heading)`` pair):

* ``succ``: int array ``[S, B]`` of successor states (``-1`` pads), including waits;
* ``cell_of``: int array ``[S]`` mapping a state to its flat cell index;
* ``h``: int array ``[S]`` of exact distances (timesteps) from each state to the goal cell
  (a large value for states that cannot reach it).

Constraints are negative and on cells: ``vertex[t]`` are cells the robot may not occupy at
``t``, ``edge[t]`` are ``(u, v)`` cell moves it may not make from ``t`` to ``t + 1``, and
``forbid_from[cell] = t0`` forbids ``cell`` at every ``t >= t0``.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import numpy as np

_KEY = np.int64(1) << np.int64(31)


@dataclass(frozen=True)
class MDD:
    """An MDD: the states of one robot per timestep over all its cost-``C`` paths.

    Attributes:
        levels: per timestep ``0..C``, the sorted state ids on some cost-``C`` path.
        cells: per timestep, the sorted distinct cells of those states.
        goal_cell: flat index of the robot's goal cell.
    """

    levels: tuple[np.ndarray, ...]
    cells: tuple[np.ndarray, ...]
    goal_cell: int

    @property
    def cost(self) -> int:
        """The path cost ``C`` (timesteps)."""
        return len(self.levels) - 1

    def width(self, t: int) -> int:
        """Number of states at timestep ``t`` (1 after the cost: the goal)."""
        return 1 if t > self.cost else int(len(self.levels[t]))

    def only_cell(self, t: int) -> int:
        """The one cell every cost-``C`` path occupies at ``t``, or ``-1`` if there are several.

        After the cost the robot sits at its goal, so the goal cell is returned.
        """
        if t > self.cost:
            return self.goal_cell
        c = self.cells[t]
        return int(c[0]) if len(c) == 1 else -1

    def cells_at(self, t: int) -> np.ndarray:
        """Sorted cells the robot may occupy at ``t``."""
        if t > self.cost:
            return np.array([self.goal_cell], dtype=np.int64)
        return self.cells[t]


def _edge_keys(pairs: Collection[tuple[int, int]]) -> np.ndarray:
    if not pairs:
        return np.zeros(0, dtype=np.int64)
    arr = np.asarray(list(pairs), dtype=np.int64).reshape(-1, 2)
    return arr[:, 0] * _KEY + arr[:, 1]


def _allowed(
    t: int,
    cells: np.ndarray,
    vertex: Mapping[int, Collection[int]],
    forbid_from: Mapping[int, int],
) -> np.ndarray:
    """Mask of the cells allowed at time ``t``."""
    ok = np.ones(len(cells), dtype=bool)
    bad = vertex.get(t)
    if bad:
        ok &= ~np.isin(cells, np.fromiter(bad, dtype=np.int64))
    if forbid_from:
        banned = [c for c, t0 in forbid_from.items() if t >= t0]
        if banned:
            ok &= ~np.isin(cells, np.asarray(banned, dtype=np.int64))
    return ok


def goal_blocked_after(
    goal_cell: int,
    cost: int,
    vertex: Mapping[int, Collection[int]],
    forbid_from: Mapping[int, int],
) -> bool:
    """Whether a robot finishing at ``cost`` would break a constraint while it waits at its goal.

    The goal rule: a path of cost ``C`` is only valid if no constraint forbids the goal cell at
    any time ``t >= C``.
    """
    if goal_cell in forbid_from:
        return True
    return any(t >= cost and goal_cell in cs for t, cs in vertex.items())


def build_mdd(
    succ: np.ndarray,
    cell_of: np.ndarray,
    h: np.ndarray,
    start: int,
    cost: int,
    goal_cell: int,
    vertex: Mapping[int, Collection[int]] | None = None,
    edge: Mapping[int, Collection[tuple[int, int]]] | None = None,
    forbid_from: Mapping[int, int] | None = None,
) -> MDD | None:
    """Build the MDD of one robot for paths of ``cost`` timesteps that end at its goal.

    Args:
        succ: ``[S, B]`` successor states per state (``-1`` pads); must include the wait.
        cell_of: ``[S]`` flat cell of each state.
        h: ``[S]`` exact distance (timesteps) from each state to the goal cell.
        start: start state id.
        cost: path cost ``C`` (timesteps); the robot is at ``goal_cell`` at ``C`` and after.
        goal_cell: flat index of the goal cell.
        vertex: ``t -> cells`` forbidden at ``t``.
        edge: ``t -> (u, v)`` cell moves forbidden from ``t`` to ``t + 1``.
        forbid_from: ``cell -> t0``: cell forbidden at every ``t >= t0``.

    Returns:
        The MDD, or ``None`` when no path of that cost obeys the constraints.

    Example:
        >>> succ = np.array([[0, 1], [1, 0]])  # two cells, each can wait or move
        >>> mdd = build_mdd(succ, np.arange(2), np.array([1, 0]), 0, 2, 1, vertex={1: {1}})
        >>> [lvl.tolist() for lvl in mdd.levels]
        [[0], [0], [1]]
    """
    vertex = vertex or {}
    edge = edge or {}
    forbid_from = forbid_from or {}
    if cost < 0 or h[start] > cost or goal_blocked_after(goal_cell, cost, vertex, forbid_from):
        return None
    if not _allowed(0, cell_of[[start]], vertex, forbid_from)[0]:
        return None
    levels = [np.array([start], dtype=np.int64)]
    for t in range(1, cost + 1):
        prev = levels[-1]
        nxt = succ[prev]
        par = np.repeat(prev, nxt.shape[1])
        nxt = nxt.ravel()
        keep = nxt >= 0
        par, nxt = par[keep], nxt[keep]
        keep = h[nxt] <= cost - t
        par, nxt = par[keep], nxt[keep]
        keep = _allowed(t, cell_of[nxt], vertex, forbid_from)
        bad_edges = edge.get(t - 1)
        if bad_edges:
            keys = cell_of[par] * _KEY + cell_of[nxt]
            keep &= ~np.isin(keys, _edge_keys(bad_edges))
        lvl = np.unique(nxt[keep])
        if len(lvl) == 0:
            return None
        levels.append(lvl)
    levels[-1] = levels[-1][cell_of[levels[-1]] == goal_cell]
    if len(levels[-1]) == 0:
        return None
    for t in range(cost - 1, -1, -1):
        cur = levels[t]
        nxt = succ[cur]
        valid = np.isin(nxt, levels[t + 1]) & (nxt >= 0)
        bad_edges = edge.get(t)
        if bad_edges:
            keys = (
                cell_of[np.repeat(cur, nxt.shape[1])] * _KEY + cell_of[np.maximum(nxt, 0)].ravel()
            )
            valid &= ~np.isin(keys, _edge_keys(bad_edges)).reshape(nxt.shape)
        levels[t] = cur[valid.any(axis=1)]
        if len(levels[t]) == 0:
            return None
    cells = tuple(np.unique(cell_of[lvl]) for lvl in levels)
    return MDD(tuple(levels), cells, int(goal_cell))


def is_cardinal_vertex(mdd: MDD, cell: int, times: range | int) -> bool:
    """Whether forbidding ``cell`` at every time in ``times`` surely raises the robot's cost.

    True when some time of the range has ``cell`` as the only cell of the MDD level (or is at
    or after the cost, with ``cell`` the goal: the robot would have to leave its goal). This is
    a sufficient condition, exact for a single timestep.
    """
    ts = range(times, times + 1) if isinstance(times, int) else times
    return any(mdd.only_cell(t) == cell for t in ts)


def is_cardinal_edge(mdd: MDD, u: int, v: int, t: int) -> bool:
    """Whether forbidding the move ``u -> v`` from ``t`` to ``t + 1`` surely raises the cost."""
    if t + 1 > mdd.cost:
        return False
    return mdd.only_cell(t) == u and mdd.only_cell(t + 1) == v


def classify(cardinal_a: bool, cardinal_b: bool) -> int:
    """Conflict type code: 2 cardinal, 1 semi-cardinal, 0 non-cardinal."""
    return int(cardinal_a) + int(cardinal_b)


def dependent(mdd_a: MDD, mdd_b: MDD, succ: np.ndarray, cell_of: np.ndarray) -> bool:
    """Whether two robots cannot both follow their MDDs without a vertex or swap conflict.

    Searches the joint MDD level by level (the robot that arrives first waits at its goal).
    Dependent robots need a combined cost above the sum of their current costs (the DG
    heuristic of Felner et al. 2018, for ``k = 0``).
    """
    horizon = max(mdd_a.cost, mdd_b.cost)
    goal_a = mdd_a.levels[-1]
    goal_b = mdd_b.levels[-1]

    def level(m: MDD, t: int, goal: np.ndarray) -> np.ndarray:
        return m.levels[t] if t <= m.cost else goal

    ca, cb = cell_of[mdd_a.levels[0]], cell_of[mdd_b.levels[0]]
    pa, pb = mdd_a.levels[0], mdd_b.levels[0]
    if ca[0] == cb[0]:
        return True
    for t in range(1, horizon + 1):
        la, lb = level(mdd_a, t, goal_a), level(mdd_b, t, goal_b)
        na = _children(pa, la, succ, t > mdd_a.cost)
        nb = _children(pb, lb, succ, t > mdd_b.cost)
        ia, ja = na
        ib, jb = nb
        cnt_b = np.bincount(ib, minlength=len(pa))
        start_b = np.concatenate([[0], np.cumsum(cnt_b)[:-1]])
        rep = cnt_b[ia]
        total = int(rep.sum())
        if total == 0:
            return True
        ga = np.repeat(ja, rep)
        par = np.repeat(ia, rep)
        within = np.arange(total) - np.repeat(np.cumsum(rep) - rep, rep)
        gb = jb[np.repeat(start_b[ia], rep) + within]
        cga, cgb = cell_of[ga], cell_of[gb]
        ok = (cga != cgb) & ~((cga == cell_of[pb[par]]) & (cgb == cell_of[pa[par]]))
        if not ok.any():
            return True
        joint = np.unique(np.stack([ga[ok], gb[ok]], axis=1), axis=0)
        pa, pb = joint[:, 0], joint[:, 1]
    return False


def _children(
    parents: np.ndarray, level: np.ndarray, succ: np.ndarray, at_goal: bool
) -> tuple[np.ndarray, np.ndarray]:
    """``(parent index, child state)`` pairs, sorted by parent index, into ``level``."""
    if at_goal:  # past its cost the robot waits at its goal state
        return np.arange(len(parents)), parents.copy()
    nxt = succ[parents]
    idx = np.repeat(np.arange(len(parents)), nxt.shape[1])
    nxt = nxt.ravel()
    ok = (nxt >= 0) & np.isin(nxt, level)
    return idx[ok], nxt[ok]


def state_graph(nbr: np.ndarray, rotation: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Successor table and state-to-cell map of the standard or rotation state graph.

    Args:
        nbr: int ``[cells, 4]`` neighbour per heading (N, E, S, W) or ``-1``
            (:func:`mapf_gym.planners.heuristics.neighbour_array`).
        rotation: False: a state is a flat cell, successors are the 4-neighbours and the wait.
            True: a state is ``cell * 4 + heading``, successors are the forward move, the turns
            left and right, and the wait.

    Returns:
        ``(succ, cell_of)``: int64 ``[S, B]`` successors (``-1`` pads) and int64 ``[S]`` cells.

    Example:
        >>> succ, cell_of = state_graph(np.array([[-1, 1, -1, -1], [-1, -1, -1, 0]]))
        >>> succ.tolist()
        [[-1, 1, -1, -1, 0], [-1, -1, -1, 0, 1]]
    """
    nbr = np.asarray(nbr, dtype=np.int64)
    cells = len(nbr)
    if not rotation:
        succ = np.concatenate([nbr, np.arange(cells, dtype=np.int64)[:, None]], axis=1)
        return succ, np.arange(cells, dtype=np.int64)
    states = np.arange(cells * 4, dtype=np.int64)
    c, hd = states // 4, states % 4
    fwd = nbr[c, hd]
    fwd = np.where(fwd >= 0, fwd * 4 + hd, -1)
    left = c * 4 + (hd + 3) % 4
    right = c * 4 + (hd + 1) % 4
    return np.stack([fwd, left, right, states], axis=1), c
