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
``forbid_from[cell] = t0`` forbids ``cell`` at every ``t >= t0``. Two robots' MDDs are
searched jointly in :mod:`~mapf_gym.planners.mdd_joint`.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import numba as nb
import numpy as np


@dataclass(frozen=True)
class MDD:
    """An MDD: the states of one robot per timestep over all its cost-``C`` paths.

    Attributes:
        flat: every level's sorted states concatenated (int64), level ``t`` at
            ``flat[offsets[t]:offsets[t + 1]]``.
        offsets: int64 ``[C + 2]`` level offsets into ``flat``.
        cell_flat: the cell of each state of ``flat``.
        single: int64 ``[C + 1]``: per level, its one cell, or ``-1`` if it has several.
        goal_cell: flat index of the robot's goal cell.
    """

    flat: np.ndarray
    offsets: np.ndarray
    cell_flat: np.ndarray
    single: np.ndarray
    goal_cell: int

    @property
    def cost(self) -> int:
        """The path cost ``C`` (timesteps)."""
        return len(self.offsets) - 2

    @cached_property
    def levels(self) -> tuple[np.ndarray, ...]:
        """Per timestep ``0..C``, the sorted state ids on some cost-``C`` path."""
        off = self.offsets
        return tuple(self.flat[off[t] : off[t + 1]] for t in range(self.cost + 1))

    @cached_property
    def cells(self) -> tuple[np.ndarray, ...]:
        """Per timestep, the sorted distinct cells of the level's states."""
        off = self.offsets
        return tuple(np.unique(self.cell_flat[off[t] : off[t + 1]]) for t in range(self.cost + 1))

    def width(self, t: int) -> int:
        """Number of states at timestep ``t`` (1 after the cost: the goal)."""
        return 1 if t > self.cost else int(self.offsets[t + 1] - self.offsets[t])

    def only_cell(self, t: int) -> int:
        """The one cell every cost-``C`` path occupies at ``t``, or ``-1`` if there are several.

        After the cost the robot sits at its goal, so the goal cell is returned.
        """
        if t > self.cost:
            return self.goal_cell
        return int(self.single[t])

    def cells_at(self, t: int) -> np.ndarray:
        """Sorted cells the robot may occupy at ``t``."""
        if t > self.cost:
            return np.array([self.goal_cell], dtype=np.int64)
        return self.cells[t]


@nb.njit(cache=True)
def _edge_banned(et, eu, ev, t, u, v):
    for i in range(len(et)):
        if et[i] == t and eu[i] == u and ev[i] == v:
            return True
    return False


@nb.njit(cache=True)
def _mdd_kernel(succ, cell_of, h, start, cost, vt, vc, et, eu, ev):
    """Forward sweep pruned by ``h``, then backward sweep; returns (flat, offsets) or empty."""
    n_states = succ.shape[0]
    nb_ = succ.shape[1]
    # vertex constraints bucketed per time: count, then fill
    vcount = np.zeros(cost + 2, np.int64)
    for i in range(len(vt)):
        if vt[i] <= cost:
            vcount[vt[i] + 1] += 1
    voff = np.cumsum(vcount)
    vcells = np.empty(voff[-1], np.int64)
    fill = voff[:-1].copy()
    for i in range(len(vt)):
        if vt[i] <= cost:
            vcells[fill[vt[i]]] = vc[i]
            fill[vt[i]] += 1
    stamp = np.full(n_states, -1, np.int64)
    cap = 64
    flat = np.empty(cap, np.int64)
    offsets = np.zeros(cost + 2, np.int64)
    for j in range(voff[0], voff[1]):
        if vcells[j] == cell_of[start]:
            return flat[:0], offsets[:0]
    flat[0] = start
    offsets[1] = 1
    n = 1
    for t in range(1, cost + 1):
        lo, hi = offsets[t - 1], offsets[t]
        for i in range(lo, hi):
            s = flat[i]
            for b in range(nb_):
                s2 = succ[s, b]
                if s2 < 0 or stamp[s2] == t or h[s2] > cost - t:
                    continue
                c2 = cell_of[s2]
                bad = False
                for j in range(voff[t], voff[t + 1]):
                    if vcells[j] == c2:
                        bad = True
                        break
                if bad or (len(et) > 0 and _edge_banned(et, eu, ev, t - 1, cell_of[s], c2)):
                    continue
                stamp[s2] = t
                if n == cap:
                    cap *= 2
                    bigger = np.empty(cap, np.int64)
                    bigger[:n] = flat[:n]
                    flat = bigger
                flat[n] = s2
                n += 1
        offsets[t + 1] = n
        if n == offsets[t]:
            return flat[:0], offsets[:0]
    # backward sweep: keep states with a kept successor; compact level by level
    keep = np.zeros(n, np.bool_)
    mark = np.full(n_states, -1, np.int64)
    for i in range(offsets[cost], offsets[cost + 1]):
        keep[i] = h[flat[i]] == 0
        if keep[i]:
            mark[flat[i]] = cost
    for t in range(cost - 1, -1, -1):
        any_kept = False
        for i in range(offsets[t], offsets[t + 1]):
            s = flat[i]
            for b in range(nb_):
                s2 = succ[s, b]
                if s2 >= 0 and mark[s2] == t + 1:
                    if len(et) > 0 and _edge_banned(et, eu, ev, t, cell_of[s], cell_of[s2]):
                        continue
                    keep[i] = True
                    break
        for i in range(offsets[t], offsets[t + 1]):
            if keep[i]:
                mark[flat[i]] = t
                any_kept = True
        if not any_kept:
            return flat[:0], offsets[:0]
    out = np.empty(n, np.int64)
    new_off = np.zeros(cost + 2, np.int64)
    m = 0
    for t in range(cost + 1):
        lo = m
        for i in range(offsets[t], offsets[t + 1]):
            if keep[i]:
                out[m] = flat[i]
                m += 1
        out[lo:m] = np.sort(out[lo:m])
        new_off[t + 1] = m
    return out[:m], new_off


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
    vertex = dict(vertex or {})
    edge = edge or {}
    forbid_from = forbid_from or {}
    if cost < 0 or h[start] > cost or goal_blocked_after(goal_cell, cost, vertex, forbid_from):
        return None
    for cell, t0 in forbid_from.items():
        for t in range(t0, cost + 1):
            vertex[t] = set(vertex.get(t, ())) | {cell}
    vt = [t for t, cs in vertex.items() for _ in cs]
    vc = [c for cs in vertex.values() for c in cs]
    ed = [(t, u, v) for t, es in edge.items() for u, v in es]
    return mdd_from_arrays(succ, cell_of, h, start, cost, goal_cell, vt, vc, ed)


def mdd_from_arrays(
    succ: np.ndarray,
    cell_of: np.ndarray,
    h: np.ndarray,
    start: int,
    cost: int,
    goal_cell: int,
    vertex_times: Sequence[int],
    vertex_cells: Sequence[int],
    edges: Sequence[tuple[int, int, int]],
) -> MDD | None:
    """:func:`build_mdd` with constraints as flat lists (what the CBS search passes).

    Vertex constraint ``i`` forbids ``vertex_cells[i]`` at ``vertex_times[i]``; ``edges`` are
    ``(t, u, v)`` forbidden moves. The goal rule is the caller's to check.
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 3)
    flat, off = _mdd_kernel(
        succ, cell_of, h, int(start), int(cost),
        np.asarray(vertex_times, dtype=np.int64), np.asarray(vertex_cells, dtype=np.int64),
        e[:, 0].copy(), e[:, 1].copy(), e[:, 2].copy(),
    )  # fmt: skip
    if len(off) == 0:
        return None
    cflat = cell_of[flat]
    lo = np.minimum.reduceat(cflat, off[:-1])
    hi = np.maximum.reduceat(cflat, off[:-1])
    return MDD(flat, off, cflat, np.where(lo == hi, lo, -1), int(goal_cell))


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


def state_graph(nbr: np.ndarray, rotation: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Successor table and state-to-cell map of the standard or rotation state graph.

    Args:
        nbr: int ``[cells, 4]`` neighbour per heading (N, E, S, W) or ``-1``
            (:meth:`mapf_gym.maps.GridMap.neighbour_array`).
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
