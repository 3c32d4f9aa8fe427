"""Optimal CBS on the kinodynamic model (continuous time), for a safety margin ``k > 0`` s.

Two robots conflict when they hold one cell at times less than ``k`` apart (the occupancy
rule of :mod:`mapf_gym.planners.kino_intervals`). A conflict is split on a time window ``W``
of length ``k`` that meets both robots' current occupancy of the cell: one child forbids the
first robot the cell during ``W``, the other forbids the second. The split is sound: if both
robots held the cell at some times ``x``, ``y`` in ``W``, their occupancies would be
``|x - y| < k`` apart, a conflict; so every conflict-free plan obeys one child. Each child
replans its robot with the continuous-time SIPP of the kinodynamic model, which returns the
earliest arrival under the forbidden windows (``KinoTable.block``), and a
conflict-avoidance table of the other robots' paths breaks ties between equal arrivals.
Nodes are expanded cheapest first (sum of arrival times, then fewest conflicts), so the first
conflict-free node is an optimal plan.

With ``k = 0`` a window would have no length, so no split could make progress (the classic
problem of continuous-time CBS, which CCBS solves with per-action unsafe intervals); this
CBS therefore needs ``k > 0``. It solves small instances (a few to about ten robots), not
the hundreds PBS or LNS plan on this model. It has bypass (a child as cheap with fewer
conflicts replaces its parent), but no heuristic or symmetry reasoning.

Window placement (:func:`conflict_window`): of all the windows that meet both occupancies,
the one in the middle, so both children move their robot as far as one window allows.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field
from typing import Any

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.kino_intervals import KinoConflict, KinoPath, find_kino_conflicts
from mapf_gym.planners.kinodynamic import KinodynamicModel, KinoSolver
from mapf_gym.planners.search import FOUND, INFEASIBLE

#: A constraint: robot may not hold ``cell`` during the open interval ``(start, end)`` s.
Window = tuple[int, float, float]


def conflict_window(conflict: KinoConflict, k: float) -> Window:
    """The window (cell, start, end) of length ``k`` both robots' occupancies meet.

    A window ``(t, t + k)`` meets both occupancies exactly when ``t`` lies between
    ``max(s_a, s_b) - k`` and ``min(e_a, e_b)``; the middle is taken, so each child moves
    its robot by at least half that range (a robot held in the cell for long is pushed past
    the other's whole stay in one split, not ``k`` at a time).

    >>> c = KinoConflict("interval", 0, 1, 5, (1.0, 4.0), (3.0, 6.0))
    >>> conflict_window(c, 0.5)
    (5, 3.25, 3.75)
    """
    (s_a, e_a), (s_b, e_b) = conflict.interval_a, conflict.interval_b
    t = 0.5 * (max(s_a, s_b) - k + min(e_a, e_b))
    return conflict.cell, t, t + k


@dataclass(eq=False)
class _Node:
    """A CBS node: every robot's path and the windows each robot must avoid."""

    paths: list[KinoPath]
    windows: dict[int, tuple[Window, ...]] = field(default_factory=dict)
    cost: float = 0.0
    conflicts: int = 0


class KinoCBS:
    """One CBS run on a kinodynamic instance (see the module docstring).

    Args:
        instance: the instance.
        model: the kinodynamic model (its ``k`` must be > 0 s).
        solver: the model's single-robot solver for ``instance``.
        cat: break ties between equal arrivals by fewest overlaps with the other paths.
    """

    def __init__(self, instance: Instance, model: KinodynamicModel, solver: KinoSolver,
                 cat: bool = True):  # fmt: skip
        if not model.k > 0:
            raise ConfigError(
                "cbs on the kinodynamic model needs a safety margin k > 0 s (a conflict is "
                f"split on a window k seconds long); got k = {model.k}"
            )
        self.n = instance.num_robots
        self.k = float(model.k)
        self.solver = solver
        self.cat = bool(cat)
        self.expanded = 0
        self.generated = 0
        self.bypasses = 0
        self.open: list[tuple[float, int, int, _Node]] = []
        self._tick = itertools.count()

    def replan(self, node: _Node, robot: int, deadline: float | None) -> tuple[Any, str]:
        """Robot ``robot``'s earliest-arrival path under its windows; (path, status)."""
        table = self.solver.new_table()
        for cell, start, end in node.windows.get(robot, ()):
            table.block(cell, start, end)
        if self.cat:
            for j, path in enumerate(node.paths):
                if j != robot and path is not None:
                    table.soft_reserve(path)
        out = self.solver.plan(robot, table, deadline=deadline)
        return out.path, out.status

    def root(self, deadline: float | None) -> str:
        """Plan every robot alone (each avoiding the earlier ones softly); the status."""
        node = _Node([None] * self.n)
        for i in range(self.n):
            path, status = self.replan(node, i, deadline)
            if status != FOUND:
                return status
            node.paths[i] = path
        self._score(node)
        self._push(node)
        return FOUND

    def _score(self, node: _Node) -> None:
        node.cost = sum(p.cost for p in node.paths)
        node.conflicts = len(find_kino_conflicts(node.paths, self.k))

    def _push(self, node: _Node) -> None:
        self.generated += 1
        heapq.heappush(self.open, (node.cost, node.conflicts, next(self._tick), node))

    def _add(self, parent: _Node, children: list[_Node]) -> None:
        """Push the children, or bypass: a child as cheap with fewer conflicts replaces both.

        The bypass child keeps the parent's windows (the new path obeys them and the new
        one too), so no plan the parent allowed is lost.
        """
        for child in children:
            if child.cost <= parent.cost + 1e-9 and child.conflicts < parent.conflicts:
                self.bypasses += 1
                self._push(_Node(child.paths, parent.windows, child.cost, child.conflicts))
                return
        for child in children:
            self._push(child)

    def lower_bound(self) -> float:
        """The least cost in OPEN (s): no plan is cheaper."""
        return self.open[0][0] if self.open else float("inf")

    def run(self, deadline: float | None) -> tuple[list[KinoPath] | None, str]:
        """Search until a conflict-free node, an empty OPEN or the deadline."""
        while self.open:
            _, _, _, node = heapq.heappop(self.open)
            found = find_kino_conflicts(node.paths, self.k, first_only=True)
            if not found:
                heapq.heappush(self.open, (node.cost, 0, next(self._tick), node))
                return node.paths, FOUND
            self.expanded += 1
            window = conflict_window(found[0], self.k)
            children = []
            for robot in (found[0].a, found[0].b):
                child = _Node(list(node.paths), dict(node.windows))
                child.windows[robot] = (*node.windows.get(robot, ()), window)
                path, status = self.replan(child, robot, deadline)
                if status == FOUND:
                    child.paths[robot] = path
                    self._score(child)
                    children.append(child)
                elif status != INFEASIBLE:
                    heapq.heappush(self.open, (node.cost, node.conflicts, next(self._tick), node))
                    return None, status
            self._add(node, children)
        return None, INFEASIBLE


def solve_kinodynamic(
    planner: Planner, instance: Instance, model: KinodynamicModel, timer: Timer, seed: int
) -> PlanResult:
    """The CBS planner's run on the kinodynamic model (its ``cat`` option applies)."""
    solver, early = planner.prepare(instance, model, timer, seed)
    if early is not None:
        return early
    search = KinoCBS(instance, model, solver, cat=getattr(planner, "cat", True))
    status = search.root(timer.deadline)
    paths = None
    if status == FOUND:
        paths, status = search.run(timer.deadline)
    stats = {
        **solver.stats(), "high_level_nodes": search.expanded,
        "generated_nodes": search.generated, "bypasses": search.bypasses,
        "lower_bound": search.lower_bound(),
    }  # fmt: skip
    if paths is not None:
        return planner.result("solved", timer, model, seed, paths=paths, instance=instance,
                              stats=stats)  # fmt: skip
    final = "infeasible" if status == INFEASIBLE else "timeout"
    return planner.result(final, timer, model, seed, stats=stats)
