"""The low level as CBS uses it: one constraint table, a conflict-avoidance table, and MDDs.

:class:`LowLevel` wraps the shared grid solver (:class:`~mapf_gym.planners.search.GridSolver`)
for :mod:`~mapf_gym.planners.cbs_core`: it applies a node's constraints (every kind of
:mod:`~mapf_gym.planners.cbs_reasoning`) to one reusable table around each search (vertex and
edge constraints in one compiled pass), keeps the other robots' paths in the soft table
(changing only the paths that differ from the last call), and builds MDDs under the same
constraints, memoised per ``(robot, constraints, cost)``: an MDD is a function of those three,
so a memoised one equals a fresh one, and the WDG pair searches, whose roots carry a node's
constraint sets, reuse the main search's MDDs through a shared :class:`MDDMemo`.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property

import numba as nb
import numpy as np

from mapf_gym.planners.cbs_reasoning import (
    EDGE,
    FINISH_AFTER,
    FINISH_BY,
    VERTEX,
    VERTEX_FROM,
    Constraint,
    CorridorReasoner,
)
from mapf_gym.planners.constraints import GridPath, move_direction
from mapf_gym.planners.mdd import MDD, mdd_from_arrays, state_graph
from mapf_gym.planners.search import GridSolver

#: MDDs a :class:`MDDMemo` keeps before dropping its oldest entries.
MDD_MEMO_SIZE = 4096


class MDDMemo:
    """MDDs by ``(robot, constraints, cost)``, oldest dropped first beyond ``size`` entries.

    Args:
        size: most entries kept.
    """

    def __init__(self, size: int = MDD_MEMO_SIZE):
        self.size = int(size)
        self.entries: dict[tuple, MDD | None] = {}
        self.hits = 0

    def get(self, key: tuple) -> tuple[bool, MDD | None]:
        """``(found, mdd)`` for ``key`` (``mdd`` may be ``None``: no path of that cost)."""
        if key in self.entries:
            self.hits += 1
            return True, self.entries[key]
        return False, None

    def put(self, key: tuple, mdd: MDD | None) -> None:
        """Store an MDD, dropping the oldest entry when full."""
        if len(self.entries) >= self.size:
            del self.entries[next(iter(self.entries))]
        self.entries[key] = mdd


@nb.njit(cache=True)
def _apply_cells(occ, edge, first_t, last_t, rows, sign):  # pragma: no cover - compiled
    """Add ``sign`` to the table entries of the constraint rows (the table covers their times).

    Rows are ``(0, cell, t0, t1)`` (vertex range) or ``(1, u, direction, t)`` (edge).
    """
    for i in range(rows.shape[0]):
        kind, a, b, c = rows[i, 0], rows[i, 1], rows[i, 2], rows[i, 3]
        if kind == 0:
            for t in range(b, c + 1):
                occ[t, a] += sign
            if sign > 0:
                first_t[a] = min(first_t[a], b)
                last_t[a] = max(last_t[a], c)
        else:
            edge[c, a, b] += sign


class LowLevel:
    """The shared low level plus what CBS keeps around it (constraint table, CAT, MDDs).

    Args:
        solver: the grid solver of the instance (standard or rotation model).
        k: robustness (timesteps).
        use_cat: break low-level ties by conflicts with the other robots' current paths.
    """

    def __init__(
        self, solver: GridSolver, k: int, use_cat: bool = True, memo: MDDMemo | None = None
    ):
        self.solver = solver
        self.k = int(k)
        self.table = solver.new_table()
        self.use_cat = use_cat
        self.succ, self.cell_of = state_graph(solver.nbr, solver.headings == 4)
        self._soft: dict[int, GridPath] = {}  # global robot -> path in the soft table
        self.memo = MDDMemo() if memo is None else memo
        self.mdds_built = 0
        self._rows: dict[tuple[Constraint, ...], np.ndarray] = {}

    def _cell_rows(self, cons: tuple[Constraint, ...]) -> np.ndarray:
        """Vertex / edge constraints of ``cons`` as int64 rows for :func:`_apply_cells`."""
        rows = self._rows.get(cons)
        if rows is None:
            width = self.table.width
            out = [(0, a, b, c) if kind == VERTEX else (1, a, move_direction(a, b, width), c)
                   for kind, a, b, c in cons if kind in (VERTEX, EDGE)]  # fmt: skip
            rows = np.array(out, dtype=np.int64).reshape(-1, 4)
            if len(self._rows) >= MDD_MEMO_SIZE:
                self._rows.clear()
            self._rows[cons] = rows
        return rows

    def _apply(self, cons: tuple[Constraint, ...], sign: int) -> None:
        t = self.table
        rows = self._cell_rows(cons)
        if len(rows):
            hard = t.hard
            need = int(np.max(np.where(rows[:, 0] == 0, rows[:, 3], rows[:, 3] + 1))) + 2
            hard.grow(need)
            hard.used = max(hard.used, need)
            _apply_cells(hard.occ, hard.edge, hard.first_t, hard.last_t, rows, sign)
        for kind, a, b, _ in cons:
            if kind == VERTEX_FROM:
                t.add_vertex_from(a, b, sign=sign)
            elif kind == FINISH_AFTER:
                t.add_finish_after(a, sign=sign)

    def sync_soft(self, agents: Sequence[int], paths: Sequence[GridPath], skip: int) -> None:
        """Make the soft table hold ``paths[i]`` for robot ``agents[i]`` except robot ``skip``.

        Robots are global ids; only the paths that changed since the last call are swapped.
        """
        if not self.use_cat:
            return
        soft, table = self._soft, self.table
        held = 0
        for agent, p in zip(agents, paths):
            cur = soft.get(agent)
            if cur is p and agent != skip:
                held += 1
                continue
            if cur is not None:
                table.soft_release(cur)
                del soft[agent]
            if agent != skip:
                table.soft_reserve(p)
                soft[agent] = p
                held += 1
        if len(soft) > held:  # robots outside ``agents``
            keep = set(agents) - {skip}
            for agent in [a for a in soft if a not in keep]:
                table.soft_release(soft.pop(agent))

    def clear_soft(self) -> None:
        """Empty the soft table."""
        self.sync_soft((), (), -1)

    def plan(
        self, agent: int, cons: Sequence[Constraint], deadline: float | None
    ) -> tuple[GridPath | None, str]:
        """Optimal path of global robot ``agent`` under ``cons`` (and the current soft table)."""
        cons = tuple(cons)
        latest = [a for kind, a, _, _ in cons if kind == FINISH_BY]
        self._apply(cons, 1)
        try:
            out = self.solver.plan(
                agent, self.table, deadline=deadline, max_cost=min(latest) if latest else None
            )
        finally:
            self._apply(cons, -1)
        return out.path, out.status

    def mdd(self, agent: int, cons: Sequence[Constraint], cost: int) -> MDD | None:
        """MDD of global robot ``agent`` for ``cost`` timesteps under ``cons`` (memoised)."""
        key = (agent, tuple(cons), cost)
        found, mdd = self.memo.get(key)
        if not found:
            mdd = self.build_mdd(agent, cons, cost)
            self.memo.put(key, mdd)
        return mdd

    def build_mdd(self, agent: int, cons: Sequence[Constraint], cost: int) -> MDD | None:
        """MDD of global robot ``agent`` for ``cost`` timesteps under ``cons``, built afresh."""
        goal = self.solver.goal_cell(agent)
        vt: list[int] = []
        vc: list[int] = []
        edges: list[tuple[int, int, int]] = []
        for kind, a, b, c in cons:
            if kind == VERTEX:
                if a == goal and c >= cost:  # the goal rule: it would wait there then
                    return None
                vt.extend(range(b, min(c, cost) + 1))
                vc.extend([a] * (min(c, cost) + 1 - b))
            elif kind == EDGE:
                edges.append((c, a, b))
            elif kind == VERTEX_FROM:
                if a == goal:
                    return None
                vt.extend(range(b, cost + 1))
                vc.extend([a] * (cost + 1 - b))
            elif kind == FINISH_BY:
                if cost > a:  # no path of this cost finishes early enough
                    return None
            elif cost <= a:  # FINISH_AFTER: no path of this cost finishes late enough
                return None
        h = self.solver.distances.get(goal)
        start = self.solver.start_state(agent)
        if h[start] > cost:
            return None
        self.mdds_built += 1
        return mdd_from_arrays(self.succ, self.cell_of, h, start, cost, goal, vt, vc, edges)

    @cached_property
    def corridors(self) -> CorridorReasoner:
        """Corridor finder of this map and model."""
        return CorridorReasoner(self.solver.nbr, self.succ, self.cell_of, self.k)
