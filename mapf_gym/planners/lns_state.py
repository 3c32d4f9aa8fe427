"""The current plan of one MAPF-LNS run: paths, reservations, neighbourhoods, objective.

:class:`LNSState` runs destroy-and-repair iterations for :class:`~mapf_gym.planners.lns.LNS`
on any :class:`~mapf_gym.planners.models.MAPFModel` whose paths have a ``cost``. Grid
models keep a (cell, timestep) :class:`~mapf_gym.planners.lns_neighbourhoods.PathTable`
for the agent-based random walks; other models (kinodynamic) keep a cell index
(:class:`~mapf_gym.planners.lns_neighbourhoods.CellVisits`) and use the shared-cell variant of
the agent-based heuristic.

With the sum of costs as the objective each repair search is bounded by the neighbourhood's
old cost (a repair that cannot match it stops inside the search). With another objective
(any cost of whole plans) the repairs are unbounded and the repaired plan is evaluated: by
the objective's tracker when it has one (told only the changed robots' paths, see
:class:`~mapf_gym.planners.objective.TrackedCost`), else whole. With ``lexicographic`` the
sum of costs comes first: repairs are bounded by it, a lower one is kept unevaluated (the
tracker is told those robots' paths when the objective is next needed), and only repairs of
equal sum of costs are evaluated; with ``lex_stall`` the run switches to the objective alone
(repairs still bounded by the old sum of costs) once the sum of costs stalled
(:meth:`LNSState.check_stall`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan, RobotPath
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.heuristics import DistanceCache
from mapf_gym.planners.lns_neighbourhoods import (
    CellVisits,
    PathTable,
    agent_neighbourhood,
    intersection_neighbourhood,
    random_neighbourhood,
    shared_cell_neighbourhood,
)
from mapf_gym.planners.models import GridModel, MAPFModel
from mapf_gym.planners.objective import CostTracker, PlanCost, finite_cost, plan_cost
from mapf_gym.planners.search import FOUND, INFEASIBLE, GridSolver, SingleAgentSolver

#: Slack (s or timesteps) on a repair's cost bound, so float sums never reject a tie.
BOUND_SLACK = 1e-6


def same_path(a: Any, b: Any) -> bool:
    """Whether two paths of one model are equal (same states, cells, headings and times)."""
    if a is b:
        return True
    if a.cost != b.cost:
        return False
    keys = ("states", "cells", "headings", "times")
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in keys if hasattr(a, k))


def improvement_tolerance(value: float) -> float:
    """Float noise allowed when comparing objective values near ``value``."""
    return 1e-9 * max(1.0, abs(value))


def improved(before: float, after: float) -> bool:
    """Whether ``after`` is a real (not float-noise) improvement on ``before``."""
    return before - after > improvement_tolerance(before)


class LNSState:
    """The plan of one LNS run with its reservation table and neighbourhood index.

    Args:
        planner: the LNS planner (options ``neighbourhood_size``, ``repair_expansion_limit``).
        instance: the instance.
        model: the model.
        solver: the model's single-agent solver for ``instance``.
        timer: the run's clock.
        seed: the run's seed (recorded in results).
        cost: the objective on whole plans, or ``None`` for the sum of costs.
        tracker: the objective's incremental tracker (used instead of ``cost`` when given).
    """

    def __init__(
        self, planner: Planner, instance: Instance, model: MAPFModel, solver: SingleAgentSolver,
        timer: Timer, seed: int, cost: PlanCost | None = None,
        tracker: CostTracker | None = None,
    ):  # fmt: skip
        self.lns = planner
        self.instance, self.model, self.solver = instance, model, solver
        self.timer, self.seed, self.cost = timer, seed, cost
        self.tracker = tracker
        # lexicographic (planner option): the sum of costs first, the objective among ties
        self.lex = cost is not None and bool(getattr(planner, "lexicographic", False))
        self.tie_value: float | None = None  # lex: the objective, None until evaluated
        self.tie_improved = False  # lex: the last iteration lowered the objective at equal SoC
        self._stale: set[int] = set()  # lex: robots whose path the tracker was not told yet
        self.n = instance.num_robots
        # lex_stall: iterations in a row without a lower SoC after which lex switches off
        stall = getattr(planner, "lex_stall", None) if self.lex else None
        sweep = -(-self.n // max(int(getattr(planner, "neighbourhood_size", 1)), 1))
        self.stall_limit = None if stall is None else max(1, math.ceil(stall * sweep))
        self.since_lower = 0  # lex: iterations since the sum of costs last fell
        self.switched_at: int | None = None
        grid = instance.grid
        self.grid_model = isinstance(model, GridModel)
        self.neighbours = grid.neighbour_table()
        self.nbr = grid.neighbour_array()
        self.degree = (self.nbr >= 0).sum(axis=1)
        self.shortest = np.array([solver.shortest_cost(i) for i in range(self.n)], np.float64)
        self.lower = float(self.shortest.sum())
        self.costs = np.zeros(self.n, np.float64)
        if self.grid_model:
            assert isinstance(solver, GridSolver)
            cells = solver.distances if solver.headings == 1 else DistanceCache(grid, headings=1)
            self.dists = [cells.get(solver.goal_cell(i)) for i in range(self.n)]
            self.visits: Any = PathTable(grid.width * grid.height)
        else:
            self.visits = CellVisits(grid.width * grid.height)
        self.table = solver.new_table()
        self.paths: list[Any] = []
        self.tabu: set[int] = set()
        self.soc = 0.0
        self.value = 0.0  # the objective of the current plan (the sum of costs by default)
        self.iterations = 0
        self.weights: list[float] = []
        self.counts = {
            "accepted": 0, "improved": 0, "rejected": 0, "repair_failed": 0, "interrupted": 0,
            "skipped": 0, "unchanged": 0,
        }  # fmt: skip
        self._robot_paths: dict[int, tuple[Any, RobotPath]] = {}
        self._best_elapsed = 0.0

    # ------------------------------------------------------------------ plan
    def _cells(self, path: Any) -> np.ndarray:
        return path.cells if self.grid_model else path.occ_cell

    def start(self, paths: list[Any]) -> None:
        """Adopt the initial plan."""
        self.paths = list(paths)
        for i, p in enumerate(self.paths):
            self.table.reserve(p)
            self.visits.add(i, self._cells(p))
            self.costs[i] = p.cost
        self.soc = float(self.costs.sum())
        self.initial_soc = self.soc
        if self.tracker is not None:
            self.tracker.update({i: self._robot_path(i, p) for i, p in enumerate(self.paths)})
        self.value = self.soc if self.cost is None or self.lex else self.evaluate()
        self.tie_value = self.evaluate() if self.lex else None
        self.initial_value = self.value
        self._best_elapsed = self.timer.elapsed()

    def _robot_path(self, i: int, path: Any) -> RobotPath:
        """Robot ``i``'s ``path`` as a :class:`RobotPath` (cached for its current path)."""
        cached = self._robot_paths.get(i)
        if cached is None or cached[0] is not path:
            cached = (path, self.model.to_robot_path(path, self.instance, i))
            if path is self.paths[i]:
                self._robot_paths[i] = cached
        return cached[1]

    def plan(self) -> Plan:
        """The current paths as a :class:`Plan`; converts only the paths that changed."""
        robot_paths = [self._robot_path(i, p) for i, p in enumerate(self.paths)]
        meta = {"planner": self.lns.name, "seed": self.seed, "k": self.model.k,
                "runtime": self.timer.elapsed()}  # fmt: skip
        return Plan(tuple(robot_paths), model=self.model.name, metadata=meta)

    def evaluate(self) -> float:
        """The objective of the current paths (from the tracker when there is one)."""
        assert self.cost is not None
        if self.tracker is not None:
            self._sync()
            return finite_cost(self.tracker.value(), self.lns.objective)
        return plan_cost(self.cost, self.plan(), self.instance)

    def _sync(self) -> None:
        """Tell the tracker the current paths of the robots it has not been told (lex)."""
        if self._stale and self.tracker is not None:
            self.tracker.update({a: self._robot_path(a, self.paths[a]) for a in self._stale})
        self._stale.clear()

    def objective(self) -> float:
        """The objective of the current plan (evaluated now if lexicographic and unknown)."""
        if not self.lex:
            return self.value
        if self.tie_value is None:
            self.tie_value = self.evaluate()
        return self.tie_value

    def at_lower_bound(self) -> bool:
        """Whether the sum of costs objective cannot improve any more."""
        return self.cost is None and self.soc <= self.lower + BOUND_SLACK

    # ------------------------------------------------------------ iteration
    def neighbourhood(self, heuristic: str, rng: np.random.Generator) -> list[int]:
        """Robots to replan, chosen by ``heuristic``."""
        size = self.lns.neighbourhood_size
        if heuristic == "random":
            return random_neighbourhood(self.n, size, rng)
        if heuristic == "agent":
            delays = self.costs - self.shortest
            if not self.grid_model:
                return shared_cell_neighbourhood(self.visits, delays, size, rng, self.tabu)
            cells = [p.cells for p in self.paths]
            delays = np.rint(delays).astype(np.int64)
            return agent_neighbourhood(
                cells, delays, self.dists, self.nbr, self.visits, size, rng, self.tabu
            )
        return intersection_neighbourhood(self.neighbours, self.visits, size, rng, self.degree)

    def check_stall(self) -> None:
        """Lexicographic with ``lex_stall``: switch to the objective alone once SoC stalled.

        The plan's objective becomes the value (evaluated now); later repairs stay bounded by
        the old sum of costs and are kept when the objective did not increase.
        """
        if not self.lex or self.stall_limit is None or self.since_lower < self.stall_limit:
            return
        self.value = self.objective()
        self.lex, self.tie_value, self.tie_improved = False, None, False
        self.switched_at = self.iterations

    def iterate(self, heuristic: str, rng: np.random.Generator) -> int:
        """One destroy-and-repair iteration; returns the neighbourhood size (0 if skipped)."""
        soc = self.soc
        size = self._iterate(heuristic, rng)
        self.since_lower = 0 if improved(soc, self.soc) else self.since_lower + 1
        return size

    def _iterate(self, heuristic: str, rng: np.random.Generator) -> int:
        self.iterations += 1
        self.tie_improved = False
        group = self.neighbourhood(heuristic, rng)
        if len(group) < 2:
            self.counts["skipped"] += 1
            return 0
        old = {a: self.paths[a] for a in group}
        for a in group:
            self.table.release(old[a])
        new, status = self._repair(group, old, rng)
        if status == FOUND and self.lex:
            status = self._judge_lex(group, old, new)
        elif status == FOUND and self.cost is not None:
            status = self._judge(group, old, new)
        if status != FOUND:
            key = "rejected" if status == "worse" else "repair_failed"
            if status != "worse" and self.timer.expired():
                key = "interrupted"
            self.counts[key] += 1
            for p in new.values():
                self.table.release(p)
            for a in group:
                self.table.reserve(old[a])
            return len(group)
        self._adopt(group, old, new)
        return len(group)

    def _repair(
        self, group: list[int], old: dict[int, Any], rng: np.random.Generator
    ) -> tuple[dict[int, Any], str]:
        """Replan ``group`` with PP in a random order, bounded by the old cost.

        With a plan-cost objective the bound is the old cost plus ``soc_slack`` per robot of
        the group (no bound when ``soc_slack`` is ``None``).
        """
        budget = sum(p.cost for p in old.values())
        plain = self.cost is not None and not self.lex and self.switched_at is None
        slack = self.lns.soc_slack if plain else 0.0
        if slack is not None:
            budget += slack * len(group)
        # the robots still to replan cost at least their shortest distances, so a robot
        # whose path would push the total over the old cost is pruned inside the search
        rest = float(self.shortest[group].sum())
        total, new = 0.0, {}
        for a in rng.permutation(group).tolist():
            rest -= float(self.shortest[a])
            bound = None if slack is None else budget - total - rest + BOUND_SLACK
            out = self.solver.plan(
                a, self.table, deadline=self.timer.deadline,
                max_expansions=self.lns.repair_expansion_limit, max_cost=bound,
            )  # fmt: skip
            if out.status != FOUND:
                return new, "worse" if out.status == INFEASIBLE else out.status
            new[a] = out.path
            self.table.reserve(out.path)
            total += out.path.cost
        return new, FOUND

    def _judge(self, group: list[int], old: dict[int, Any], new: dict[int, Any]) -> str:
        """Evaluate the repaired plan with the objective: ``"found"`` to keep it.

        A repair that gave every robot its old path again keeps the objective unevaluated.
        """
        if all(same_path(new[a], old[a]) for a in group):
            self.counts["unchanged"] += 1
            self._pending = self.value
            return FOUND
        current = self.objective()
        # the old paths' RobotPath objects, so that a revert tells the tracker the very
        # objects it had (a tracker may keep their conversion instead of redoing it)
        before = {a: self._robot_path(a, old[a]) for a in group} if self.tracker else {}
        for a in group:
            self.paths[a] = new[a]
        if self.tracker is not None:
            self.tracker.update({a: self._robot_path(a, new[a]) for a in group})
        value = self.evaluate()
        for a in group:
            self.paths[a] = old[a]
        if value > current + improvement_tolerance(current):
            if self.tracker is not None:
                self.tracker.update(before)
                self._robot_paths.update({a: (old[a], before[a]) for a in group})
            return "worse"
        self._pending = value
        return FOUND

    def _judge_lex(self, group: list[int], old: dict[int, Any], new: dict[int, Any]) -> str:
        """Lexicographic: keep a lower sum of costs unevaluated; evaluate a tie (``"found"``).

        The repair is bounded by the old sum of costs, so it is lower or equal. A lower one
        is kept and its robots marked for the tracker; a tie with changed paths is judged by
        the objective (:meth:`_judge`), and counts in ``tie_improved`` when it lowered it.
        """
        if improved(sum(p.cost for p in old.values()), sum(p.cost for p in new.values())):
            self._stale.update(group)
            self.tie_value = None
            return FOUND
        if all(same_path(new[a], old[a]) for a in group):
            self.counts["unchanged"] += 1
            return FOUND
        before = self.objective()
        status = self._judge(group, old, new)
        if status == FOUND:
            self.tie_improved = improved(before, self._pending)
            self.tie_value = self._pending
        return status

    def _adopt(self, group: list[int], old: dict[int, Any], new: dict[int, Any]) -> None:
        before = self.value
        for a in group:
            self.visits.remove(a)
            self.paths[a] = new[a]
            self.costs[a] = new[a].cost
            self.visits.add(a, self._cells(new[a]))
        self.soc = float(self.costs.sum())
        self.value = self.soc if self.cost is None or self.lex else self._pending
        self.counts["accepted"] += 1
        if improved(before, self.value) or self.tie_improved:
            self.counts["improved"] += 1
            self._best_elapsed = self.timer.elapsed()

    # -------------------------------------------------------------- results
    def stats(self) -> dict[str, Any]:
        """Statistics of the run so far."""
        out: dict[str, Any] = {
            **self.solver.stats(), **self.counts, "iterations": self.iterations,
            "lower_bound": self.lower, "initial_soc": getattr(self, "initial_soc", None),
            "objective": self.objective() if self.paths else self.value,
        }  # fmt: skip
        if self.stall_limit is not None:
            out["switched_at"] = self.switched_at
        if self.weights:
            out["weights"] = self.weights
        return out

    def result(self) -> PlanResult:
        """The current (best) plan as a result."""
        plan = self.plan()
        makespan = float(self.costs.max(initial=0.0))
        return PlanResult(
            plan, "solved", self.timer.elapsed(), soc=self.soc, makespan=makespan,
            stats=self.stats(), planner=self.lns.name, model=self.model.name, k=self.model.k,
            seed=self.seed, elapsed=self._best_elapsed,
        )  # fmt: skip
