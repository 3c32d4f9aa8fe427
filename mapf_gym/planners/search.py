"""The shared single-agent low level: numba space-time A* over a grid model's state graph.

:class:`GridSolver` runs the A* of :mod:`~mapf_gym.planners.grid_astar` or the safe-interval
search of :mod:`~mapf_gym.planners.grid_sipp` (option ``low_level``; both optimal, same costs).

Every grid planner (PP, PBS, CBS, LNS) calls :meth:`GridSolver.plan` with a
:class:`~mapf_gym.planners.constraints.ConstraintTable`. The search is an exact A* over
``(state, time)`` with unit-cost actions (so ``g`` is the time), where the state is a cell
(standard model) or ``cell * 4 + heading`` (rotation model). Properties:

* **optimal**: it returns a minimum-arrival-time path that respects every hard entry of the
  table and the goal rule (the robot stays at its goal forever after arriving); among those,
  it prefers fewer soft conflicts (then later arrival of ties is broken towards larger ``g``).
* **complete and terminating**: after ``table.static_time()`` nothing changes, so time is
  collapsed there; the state space is finite and an exhausted search proves that no path
  exists under the table (status ``"infeasible"``).
* **start rule**: every robot sits at its start at time 0, so no other robot may be there at
  times ``0..k``; the search prunes those states (sound: every valid plan obeys it).
* **time-bounded**: ``deadline`` (``time.perf_counter()`` seconds) or ``max_expansions``
  stop it with status ``"timeout"``; the kernel checks the clock and Ctrl-C every 1024
  expansions (:mod:`mapf_gym.planners.stop`).

The heuristic is the exact BFS distance of :mod:`mapf_gym.planners.heuristics`, raised to the
earliest time the goal is free for good (``table.goal_last(goal) + 1``).

Other models (e.g. kinodynamic SIPP) implement :class:`SingleAgentSolver` with their own table
type that offers the same ``reserve`` / ``release`` methods, so PP and PBS run on them unchanged.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import numpy as np

from mapf_gym.maps.instance import Instance
from mapf_gym.planners.constraints import NEVER, ConstraintTable, GridPath
from mapf_gym.planners.grid_astar import astar_kernel
from mapf_gym.planners.grid_sipp import check_low_level, choose_low_level, sipp_kernel
from mapf_gym.planners.heuristics import UNREACHABLE, DistanceCache
from mapf_gym.planners.stop import deadline_ns, resume_interrupt

#: Outcome statuses of a single-agent search.
FOUND, INFEASIBLE, TIMEOUT = "found", "infeasible", "timeout"


@dataclass(frozen=True)
class SearchOutcome:
    """Result of one single-agent search.

    Attributes:
        path: the path found (model-specific type with a ``cost`` attribute), or ``None``.
        status: ``"found"``, ``"infeasible"`` (no path exists under the constraints) or
            ``"timeout"`` (deadline or expansion budget hit).
        expanded: search nodes expanded.
    """

    path: Any
    status: str
    expanded: int = 0


class SingleAgentSolver(ABC):
    """The single-agent planner of one model on one instance (what high levels call).

    Attributes:
        calls: number of :meth:`plan` calls so far.
        expanded: total nodes expanded so far.
    """

    def __init__(self) -> None:
        self.calls = 0
        self.expanded = 0

    @abstractmethod
    def new_table(self) -> Any:
        """A fresh, empty constraint/reservation table for :meth:`plan`.

        The table must offer ``reserve(path)`` and ``release(path)`` (block / unblock another
        robot's path including its stay at the goal).
        """

    @abstractmethod
    def plan(
        self,
        agent: int,
        table: Any,
        *,
        deadline: float | None = None,
        max_expansions: int | None = None,
    ) -> SearchOutcome:
        """Plan robot ``agent`` from its start to its goal under ``table``."""

    @abstractmethod
    def shortest_cost(self, agent: int) -> float:
        """Cost of the robot's path when nobody else is around (a lower bound)."""

    def stats(self) -> dict[str, int]:
        """Counters for :attr:`PlanResult.stats`."""
        return {"low_level_calls": self.calls, "expanded": self.expanded}


class GridSolver(SingleAgentSolver):
    """Space-time A* for the standard (``headings=1``) and rotation (``headings=4``) models.

    Args:
        instance: the instance (starts, goals, start headings).
        k: k-robustness of the tables it creates (timesteps).
        headings: 1 (standard) or 4 (rotation: state ``cell * 4 + heading``).
        low_level: ``"astar"`` (this module's space-time A*), ``"sipp"`` (safe intervals,
            :mod:`~mapf_gym.planners.grid_sipp`) or ``"auto"`` (per call, see
            :func:`choose_low_level`). Both return paths of the same (optimal) cost.

    """

    def __init__(self, instance: Instance, k: int = 0, headings: int = 1, low_level: str = "auto"):
        super().__init__()
        self.low_level = check_low_level(low_level)
        self.sipp_calls = 0
        self.instance = instance
        self.k = int(k)
        self.headings = headings
        self.distances = DistanceCache(instance.grid, headings)
        self.nbr = self.distances.nbr
        w = instance.grid.width
        self._goals = (instance.goals[:, 1] * w + instance.goals[:, 0]).astype(np.int64)
        cells = instance.starts[:, 1] * w + instance.starts[:, 0]
        if headings == 4:
            hd = [instance.start_heading(i) for i in range(instance.num_robots)]
            self._starts = (cells * 4 + np.asarray(hd, dtype=np.int64)).astype(np.int64)
        else:
            self._starts = cells.astype(np.int64)
        self._start_owner = np.full(instance.grid.width * instance.grid.height, -1, np.int64)
        self._start_owner[cells] = np.arange(instance.num_robots)
        self._gen = 0
        self._mark = np.zeros(0, np.int32)
        self._bestc = np.zeros(0, np.int16)
        self._sbestg = np.zeros(len(self.nbr) * headings, np.int64)
        self._empty3 = np.zeros((0, 1, 4), np.int16)
        self._empty2 = np.zeros((0, 1), np.int16)
        num_cells = len(self.nbr)
        self._cell_gen = np.zeros(num_cells, np.int64)
        self._cell_first = np.zeros(num_cells, np.int64)
        self._sipp_gen = 0

    def stats(self) -> dict[str, int]:
        """Counters for :attr:`PlanResult.stats`, with ``sipp_calls`` (calls run by SIPP)."""
        return {**super().stats(), "sipp_calls": self.sipp_calls}

    def new_table(self) -> ConstraintTable:
        """An empty :class:`ConstraintTable` for this grid and ``k``."""
        return ConstraintTable(self.instance.grid, k=self.k)

    def start_state(self, agent: int) -> int:
        """Start state of a robot (cell, or ``cell * 4 + heading``)."""
        return int(self._starts[agent])

    def goal_cell(self, agent: int) -> int:
        """Goal of a robot as a flat cell index."""
        return int(self._goals[agent])

    def shortest_cost(self, agent: int) -> float:
        """BFS distance from the robot's start state to its goal (timesteps; inf if none)."""
        d = int(self.distances.get(self.goal_cell(agent))[self.start_state(agent)])
        return float("inf") if d >= UNREACHABLE else float(d)

    def _buffers(self, size: int) -> None:
        if len(self._mark) < size:
            size = max(size, int(len(self._mark) * 1.5))
            self._mark = np.zeros(size, np.int32)
            self._bestc = np.zeros(size, np.int16)
            self._gen = 0
        self._gen += 1
        if self._gen >= 2**30 - 1:
            self._mark[:] = 0
            self._gen = 1

    def plan(
        self,
        agent: int,
        table: ConstraintTable,
        *,
        deadline: float | None = None,
        max_expansions: int | None = None,
        max_cost: int | None = None,
    ) -> SearchOutcome:
        """Optimal path of robot ``agent`` under ``table`` (see the module docstring).

        Args:
            agent: robot index.
            table: hard/soft constraints (soft entries are used when any were added).
            deadline: ``time.perf_counter()`` time at which to give up (status timeout).
            max_expansions: node budget (status timeout when exceeded).
            max_cost: only paths arriving by this time (timesteps) are wanted: states that
                cannot reach the goal by then are pruned, and status ``"infeasible"`` then
                means no path of cost ``<= max_cost`` exists. The path found, when one is, is
                the same as without the bound (high levels that would reject a costlier path,
                e.g. LNS repairs, stop early).

        Returns:
            A :class:`SearchOutcome` whose path is a :class:`GridPath`.
        """
        self.calls += 1
        goal = self.goal_cell(agent)
        goal_last = table.goal_last(goal)
        if goal_last >= NEVER:
            return SearchOutcome(None, INFEASIBLE, 0)
        if deadline is not None and time.perf_counter() >= deadline:
            return self._done(None, TIMEOUT, 0)
        max_g = 2**40 if max_cost is None else int(max_cost)
        budget = 2**62 if max_expansions is None else int(max_expansions)
        args = (agent, goal, table, goal_last, budget, max_g, deadline_ns(deadline))
        if choose_low_level(self.low_level, table, self.headings, self.k) == "sipp":
            code, states, n = self._sipp(*args)
        else:
            code, states, n = self._astar(*args)
        resume_interrupt()
        if code == 0:
            cells = states // self.headings if self.headings > 1 else states
            return self._done(GridPath(states, cells), FOUND, n)
        return self._done(None, INFEASIBLE if code == 1 else TIMEOUT, n)

    def _soft_arrays(self, table: ConstraintTable) -> tuple[np.ndarray, np.ndarray]:
        if table.num_soft > 0:
            return table.soft.occ, table.soft.edge
        return self._empty2, self._empty3

    def _astar(self, agent, goal, table, goal_last, budget, max_g, deadline):
        """Run the space-time A* kernel (:mod:`~mapf_gym.planners.grid_astar`)."""
        t_static = max(table.static_time(), self.k + 1)  # the start rule lasts until k
        self._buffers(len(self.nbr) * self.headings * (t_static + 1))
        hard, soft = table.hard, table.soft
        soft_occ, soft_edge = self._soft_arrays(table)
        return astar_kernel(
            self.start_state(agent), goal, self.headings, self.nbr, self.distances.get(goal),
            hard.occ, hard.edge, hard.park_from, soft_occ, soft_edge, soft.park_from,
            table.num_soft > 0, t_static, goal_last, budget, self._mark, self._bestc,
            self._sbestg, self._gen, self._start_owner, agent, self.k, max_g, deadline,
        )  # fmt: skip

    def _sipp(self, agent, goal, table, goal_last, budget, max_g, deadline):
        """Run the SIPP kernel (:mod:`~mapf_gym.planners.grid_sipp`): ``(code, states, n)``."""
        self.sipp_calls += 1
        self._sipp_gen += 1
        hard, soft = table.hard, table.soft
        soft_occ, soft_edge = self._soft_arrays(table)
        return sipp_kernel(
            self.start_state(agent), goal, self.headings, self.nbr, self.distances.get(goal),
            hard.occ, hard.edge, hard.park_from, min(hard.used, len(hard.occ)),
            (hard.first_t, hard.last_t), soft_occ, soft_edge, soft.park_from,
            table.num_soft > 0, goal_last, budget, self._start_owner, agent, self.k, max_g,
            deadline, self._cell_gen, self._cell_first, self._sipp_gen,
        )  # fmt: skip

    def _done(self, path: GridPath | None, status: str, expanded: int) -> SearchOutcome:
        self.expanded += expanded
        return SearchOutcome(path, status, expanded)
