"""Symmetry reasoning for CBS: target and corridor splits (after Li et al., CBSH2-RTC).

A plain CBS split forbids one cell at one time (range) to each robot of a conflict. Some
conflicts then need many splits in a row (a robot parked at its goal and another one passing
it at every later time; two robots meeting head-on in a corridor at every later time). The
splits here branch on one stronger pair of constraints instead; each pair is **sound**: every
conflict-free solution obeys one of the two branches, so no solution is lost and the search
stays optimal.

* **Target** (conflict ``a`` parked at its goal ``g`` since its arrival ``A``, ``b`` at ``g``
  at ``t_b``, ``A <= t_b + k``; after CBSH2-RTC's length constraints): either ``a`` finishes
  after ``T = t_b + k`` (a length constraint: it may still pass ``g`` earlier), or ``a``
  finishes by ``T`` and **every** other robot stays off ``g`` at every time ``>= t_b``.
  Proof: the branches split the solutions on ``a``'s arrival ``A' > T`` or ``A' <= T``. In
  the second case ``a`` occupies ``g`` from ``A'`` on, so any robot at ``g`` at a time
  ``>= A' - k`` conflicts with it, and ``t_b = T - k >= A' - k``: a conflict-free solution
  keeps every other robot off ``g`` from ``t_b`` on. One split thus settles ``a``'s goal for
  every robot that passes it later, not only for ``b``.
* **Corridor** (the conflict lies inside a chain of degree-2 cells of length ``L`` moves
  between its end cells, ``a`` leaves it at end ``e_a`` and ``b`` at the other end ``e_b``,
  neither starts inside): ``a`` may not be at ``e_a`` during ``[0, T_a]`` or ``b`` may not be
  at ``e_b`` during ``[0, T_b]``, with ``T_a = min(t'_a - 1, t_b + L + k)``, where ``t_b`` is
  a lower bound on when ``b`` can reach ``e_b`` and ``t'_a`` one on when ``a`` can reach
  ``e_a`` without entering the corridor (breadth-first distances, ignoring constraints).
  Proof: a robot at its end before ``t'`` crossed the whole corridor from the other end; two
  robots crossing it in opposite directions at overlapping times meet (vertex or swap
  conflict); otherwise one enters after the other left (more than ``k`` steps later), and
  then arrives after ``t_other + L + k``.

* **Corridor-target** (the same corridor, but robot ``m``'s goal ``g`` lies inside it, ``m``
  and the other robot ``o`` start outside it, and ``o`` crosses it from end ``e_in`` to end
  ``e_out``): let ``B = min(d(s_m, e_in) + d(e_in, g), d(s_o, e_out) + 1 + d(e_out, g))``
  (breadth-first distances ignoring constraints; ``d`` along the corridor counts its
  moves) and ``D_o`` the time ``o`` needs to reach ``e_out`` without entering the corridor.
  Either ``m`` finishes after ``B - 1``, or ``m`` finishes by ``B - 1``, every other robot
  stays off ``g`` from ``B - 1 - k`` on (as in the target split), and ``o`` is not at
  ``e_out`` during ``[0, D_o - 1]``. Proof: take a solution in which ``o`` first reaches
  ``e_out`` through the corridor (it entered from ``e_in``: its start is outside and it was
  not at ``e_out`` before), and let ``m`` enter the corridor for the last time from end
  ``e_s`` at ``tau + 1``; it stays inside from then on (its goal is inside). If ``e_s = e_in``,
  ``m`` arrives no earlier than ``d(s_m, e_in) + d(e_in, g)``. If ``e_s = e_out``, ``o`` cannot
  still be inside or enter after ``tau`` (it would have to pass ``m`` in a chain of
  degree-2 cells: a vertex or swap conflict), so it left through ``e_out`` before ``tau``
  and ``m`` arrives no earlier than ``d(s_o, e_out) + 1 + d(e_out, g)``. So ``m`` finishing
  by ``B - 1`` leaves ``o`` only ways to ``e_out`` around the corridor, which take ``D_o``.
  The argument uses only vertex and swap conflicts, so it holds for every ``k``.

Rectangle reasoning is in :mod:`~mapf_gym.planners.cbs_rectangle`. Both splits here work on
the standard and rotation models and for any ``k``; when a conflict does not qualify, or the
current paths would not violate the branches (no progress), the caller falls back to the
plain split.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from mapf_gym.planners.conflicts import Conflict

#: Constraint kinds: ``(VERTEX, cell, t0, t1)`` (cell forbidden over ``[t0, t1]``),
#: ``(EDGE, u, v, t)`` (move forbidden leaving at ``t``), ``(VERTEX_FROM, cell, t, 0)`` (cell
#: forbidden at every time ``>= t``), ``(FINISH_AFTER, t, 0, 0)`` (arrival must be ``> t``)
#: and ``(FINISH_BY, t, 0, 0)`` (arrival must be ``<= t``).
VERTEX, EDGE, VERTEX_FROM, FINISH_AFTER, FINISH_BY = 0, 1, 2, 3, 4
Constraint = tuple[int, int, int, int]


class Branch(NamedTuple):
    """One branch of a split: robot ``agent`` gets ``cons``, every other robot ``others``.

    ``extra`` holds further ``(robot, constraints)`` pairs of the same branch.
    """

    agent: int
    cons: tuple[Constraint, ...]
    others: tuple[Constraint, ...] = ()
    extra: tuple[tuple[int, tuple[Constraint, ...]], ...] = ()


#: A split: its branches.
Branches = list[Branch]
_FAR = 2**30


def target_split(c: Conflict, arrival_a: int, k: int) -> list[Branch] | None:
    """The target split of a ``"target"`` conflict (``a`` parked), or ``None`` if it does not apply.

    Args:
        c: the conflict; ``c.a`` is the robot parked at its goal ``c.cell``.
        arrival_a: ``a``'s current arrival time (timesteps).
        k: robustness (timesteps).
    """
    if c.kind != "target" or arrival_a > c.t_b + k:
        return None
    t = c.t_b + k
    return [
        Branch(c.a, ((FINISH_AFTER, t, 0, 0),)),
        Branch(c.a, ((FINISH_BY, t, 0, 0),), ((VERTEX_FROM, c.cell, c.t_b, 0),)),
    ]


@nb.njit(cache=True)
def _reach(succ, cell_of, start, blocked, target):
    """Fewest timesteps from state ``start`` to cell ``target`` avoiding ``blocked`` cells."""
    n = succ.shape[0]
    dist = np.full(n, -1, np.int64)
    queue = np.empty(n, np.int64)
    dist[start] = 0
    queue[0] = start
    head, tail = 0, 1
    while head < tail:
        s = queue[head]
        head += 1
        if cell_of[s] == target:
            return dist[s]
        for j in range(succ.shape[1]):
            s2 = succ[s, j]
            if s2 >= 0 and dist[s2] < 0 and not blocked[cell_of[s2]]:
                dist[s2] = dist[s] + 1
                queue[tail] = s2
                tail += 1
    return _FAR


class CorridorReasoner:
    """Finds the corridor of a conflict and its split (see the module docstring).

    Args:
        nbr: int ``[cells, 4]`` neighbour table of the map (``-1``: none).
        succ: ``[S, B]`` successor states of the model's state graph.
        cell_of: ``[S]`` cell of each state.
        k: robustness (timesteps).
    """

    def __init__(self, nbr: np.ndarray, succ: np.ndarray, cell_of: np.ndarray, k: int):
        self.nbr = np.asarray(nbr)
        self.degree = (self.nbr >= 0).sum(axis=1)
        self.succ, self.cell_of, self.k = succ, cell_of, int(k)
        self._chains: dict[int, tuple[np.ndarray, int, int] | None] = {}
        self._reach: dict[tuple[int, int, int], int] = {}

    def chain(self, cell: int) -> tuple[np.ndarray, int, int] | None:
        """``(interior cells in order, end before the first, end after the last)`` or ``None``.

        The interior is the maximal run of degree-2 cells through ``cell``; ``None`` when
        ``cell`` has another degree, or the run is a ring or has the same cell at both ends.
        """
        if cell in self._chains:
            return self._chains[cell]
        out = None
        if self.degree[cell] == 2:
            n0, n1 = (int(v) for v in self.nbr[cell] if v >= 0)
            side0, end0 = self._walk(cell, n0)
            side1, end1 = self._walk(cell, n1)
            if end0 != cell and end1 != cell and end0 != end1:
                interior = np.array([*reversed(side0), cell, *side1], dtype=np.int64)
                out = (interior, end0, end1)
                for c in interior.tolist():
                    self._chains[c] = out
        self._chains[cell] = out
        return out

    def _walk(self, frm: int, cur: int) -> tuple[list[int], int]:
        """Degree-2 cells from ``cur`` on, away from ``frm``, and the first other cell."""
        seen, prev = [], frm
        while self.degree[cur] == 2 and cur != frm and len(seen) < len(self.degree):
            seen.append(cur)
            a, b = (int(v) for v in self.nbr[cur] if v >= 0)
            prev, cur = cur, (b if a == prev else a)
        return seen, cur

    def _distance(self, start: int, cell: int, interior: np.ndarray | None) -> int:
        """Timesteps from state ``start`` to ``cell`` (avoiding ``interior`` if given), cached."""
        key = (int(start), int(cell), -1 if interior is None else int(interior[0]))
        d = self._reach.get(key)
        if d is None:
            blocked = np.zeros(len(self.degree), np.bool_)
            if interior is not None:
                blocked[interior] = True
            d = int(_reach(self.succ, self.cell_of, int(start), blocked, int(cell)))
            self._reach[key] = d
        return d

    def split(
        self, c: Conflict, cells: tuple[np.ndarray, np.ndarray], starts: tuple[int, int]
    ) -> Branches | None:
        """The corridor split of conflict ``c``, or ``None`` if it does not apply.

        Args:
            c: a vertex or edge conflict between robots ``c.a`` and ``c.b``.
            cells: the two robots' current cell paths (``a``'s first).
            starts: the two robots' start states.
        """
        found = self.chain(c.cell) or (self.chain(c.cell2) if c.kind == "edge" else None)
        if found is None:
            return None
        interior, end0, end1 = found
        inside = set(interior.tolist())
        if any(int(self.cell_of[s]) in inside for s in starts):
            return None
        exits = [_first_exit(p, t, inside, end0, end1) for p, t in zip(cells, (c.t_a, c.t_b))]
        if exits[0] is None or exits[1] is None or exits[0][0] == exits[1][0]:
            return None
        length = len(interior) + 1
        bounds = []
        for me, other in ((0, 1), (1, 0)):
            end = exits[me][0]
            avoid = self._distance(starts[me], end, interior)
            rival = self._distance(starts[other], exits[other][0], None)
            bound = min(avoid - 1, rival + length + self.k)
            if exits[me][1] > bound:  # the current path obeys the branch already
                return None
            bounds.append((end, bound))
        return [Branch(c.a, ((VERTEX, bounds[0][0], 0, bounds[0][1]),)),
                Branch(c.b, ((VERTEX, bounds[1][0], 0, bounds[1][1]),))]  # fmt: skip

    def target_split(
        self,
        c: Conflict,
        cells: tuple[np.ndarray, np.ndarray],
        starts: tuple[int, int],
        goals: tuple[int, int],
    ) -> list[Branch] | None:
        """The corridor-target split of conflict ``c`` (module docstring), or ``None``.

        Args:
            c: a vertex or edge conflict between robots ``c.a`` and ``c.b``.
            cells: the two robots' current cell paths (``a``'s first).
            starts: the two robots' start states.
            goals: the two robots' goal cells.
        """
        found = self.chain(c.cell) or (self.chain(c.cell2) if c.kind == "edge" else None)
        if found is None:
            return None
        interior, end0, end1 = found
        pos = {int(v): i for i, v in enumerate(interior.tolist())}
        inside = [g in pos for g in goals]
        if inside[0] == inside[1] or any(int(self.cell_of[s]) in pos for s in starts):
            return None
        m, o = (0, 1) if inside[0] else (1, 0)
        out = _first_exit(cells[o], (c.t_a, c.t_b)[o], set(pos), end0, end1)
        if out is None:
            return None
        e_out, t_exit = out
        e_in = end1 if e_out == end0 else end0
        j = pos[goals[m]]
        along = {end0: j + 1, end1: len(interior) - j}  # moves from each end to the goal
        bound = min(self._distance(starts[m], e_in, None) + along[e_in],
                    self._distance(starts[o], e_out, None) + 1 + along[e_out])  # fmt: skip
        detour = self._distance(starts[o], e_out, interior)
        if len(cells[m]) - 1 > bound - 1 or t_exit > detour - 1:
            return None  # a branch would not change the current paths
        rm, ro = (c.a, c.b)[m], (c.a, c.b)[o]
        late = (VERTEX_FROM, goals[m], max(bound - 1 - self.k, 0), 0)
        # no way around: then ``o`` never reaches its exit in the second branch
        away = (VERTEX_FROM, e_out, 0, 0) if detour >= _FAR else (VERTEX, e_out, 0, detour - 1)
        return [
            Branch(rm, ((FINISH_AFTER, bound - 1, 0, 0),)),
            Branch(rm, ((FINISH_BY, bound - 1, 0, 0),), (late,), ((ro, (away,)),)),
        ]


def _first_exit(
    cells: np.ndarray, t: int, inside: set[int], end0: int, end1: int
) -> tuple[int, int] | None:
    """``(end, time)`` of the robot's first visit to a corridor end after it is inside at ``t``.

    In a swap the robot may be at an end at ``t`` and inside at ``t + 1``; ``None`` when it
    is not inside then, or never leaves (its goal is in the corridor).
    """
    last = len(cells) - 1
    t = min(t, last)
    if int(cells[t]) not in inside:
        t = min(t + 1, last)
        if int(cells[t]) not in inside:
            return None
    rest = cells[t:]
    hits = np.flatnonzero((rest == end0) | (rest == end1))
    if len(hits) == 0:
        return None
    i = int(hits[0])
    return int(rest[i]), i + t
