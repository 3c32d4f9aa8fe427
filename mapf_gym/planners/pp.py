"""Prioritized planning (PP) and its anytime random-restart variant (``pp-restarts``).

PP plans the robots one at a time in a priority order; each robot gets an optimal path that
avoids every earlier robot's path, including the earlier robots' stays at their goals
(k-robust when the model is). It runs on any :class:`~mapf_gym.planners.models.MAPFModel`.

Priority orders (option ``order``):
    * ``"random"`` (default): a random permutation drawn from the seed;
    * ``"shortest"``: robots with the shortest start-goal distance first (ties by index);
    * ``"longest"``: the longest distance first;
    * ``"index"``: robot 0 first.

Statuses: ``solved``; ``infeasible`` when some robot's goal is unreachable from its start
(a proof); ``timeout`` when the time limit ran out; ``failed`` when a robot had no path
given the earlier ones (PP is incomplete: another order may succeed; ``stats["failed_robot"]``
names the robot).

``pp-restarts`` reruns PP with fresh random orders until the time limit (or ``max_restarts``),
keeping the lowest sum of costs (or the lowest ``objective``, any cost of whole plans, see
:mod:`~mapf_gym.planners.objective`); it yields every improvement and, for the sum of costs,
stops early when the plan's sum of costs equals the lower bound (the sum of shortest
distances).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.grid_sipp import check_low_level
from mapf_gym.planners.models import MAPFModel
from mapf_gym.planners.objective import Objective, plan_cost, resolve_objective
from mapf_gym.planners.registry import register
from mapf_gym.planners.search import FOUND, TIMEOUT, SingleAgentSolver

ORDERS = ("random", "shortest", "longest", "index")


def priority_order(
    solver: SingleAgentSolver, num_robots: int, order: str, rng: np.random.Generator
) -> np.ndarray:
    """Robot indices in planning order (see the module docstring for ``order``)."""
    if order == "random":
        return rng.permutation(num_robots)
    if order == "index":
        return np.arange(num_robots)
    dist = np.array([solver.shortest_cost(i) for i in range(num_robots)])
    key = dist if order == "shortest" else -dist
    return np.lexsort((np.arange(num_robots), key))


def plan_in_order(
    solver: SingleAgentSolver,
    order: Sequence[int],
    num_robots: int,
    deadline: float,
    cost_bound: float = float("inf"),
) -> tuple[list[Any] | None, str, int]:
    """Plan robots one by one in ``order``, each avoiding all earlier ones.

    Args:
        solver: the model's single-agent solver.
        order: robot indices, highest priority first.
        num_robots: number of robots (length of the returned list).
        deadline: ``time.perf_counter()`` time to give up.
        cost_bound: abandon (status ``"bound"``) once the partial sum of costs reaches it.

    Returns:
        ``(paths, status, robot)``: the paths (indexed by robot) or ``None``; status
        ``"found"``, ``"infeasible"`` (robot ``robot`` had no path), ``"timeout"`` or
        ``"bound"``; ``robot`` is the robot that failed (-1 if none).
    """
    table = solver.new_table()
    paths: list[Any] = [None] * num_robots
    total = 0.0
    for agent in order:
        agent = int(agent)
        out = solver.plan(agent, table, deadline=deadline)
        if out.status != FOUND:
            return None, out.status, agent
        paths[agent] = out.path
        total += out.path.cost
        if total >= cost_bound:
            return None, "bound", agent
        table.reserve(out.path)
    return paths, FOUND, -1


def _check_order(order: str) -> str:
    if order not in ORDERS:
        raise ConfigError(f"unknown PP order {order!r}; expected one of {ORDERS}")
    return order


@register("pp")
class PrioritizedPlanning(Planner):
    """Prioritized planning with one priority order.

    Args:
        order: ``"random"`` (seeded, default), ``"shortest"``, ``"longest"`` or ``"index"``.
        low_level: grid low level: ``"auto"`` (default: the faster per call), ``"astar"``
            (space-time A*) or ``"sipp"`` (safe intervals); same optimal costs.
    """

    anytime = False

    def __init__(self, order: str = "random", low_level: str = "auto"):
        self.order = _check_order(order)
        self.low_level = check_low_level(low_level)

    def run(self, instance: Instance, model: MAPFModel, timer: Timer, seed: int) -> PlanResult:
        """Plan every robot in one priority order."""
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        n = instance.num_robots
        order = priority_order(solver, n, self.order, np.random.default_rng(seed))
        paths, status, robot = plan_in_order(solver, order, n, timer.deadline)
        stats = solver.stats()
        if paths is not None:
            return self.result("solved", timer, model, seed, paths=paths, instance=instance,
                               stats=stats)  # fmt: skip
        stats["failed_robot"] = robot
        final = "timeout" if status == TIMEOUT or timer.expired() else "failed"
        return self.result(final, timer, model, seed, stats=stats)


@register("pp-restarts")
class PrioritizedPlanningRestarts(Planner):
    """Anytime PP: random restarts until the time limit, keeping the best plan.

    Args:
        order: order of the first run (later runs use seeded random orders).
        max_restarts: stop after this many runs (``None``: run until the time limit or until
            the plan reaches the lower bound).
        objective: what "best" means: ``"soc"`` (default; runs that cannot beat the best sum
            of costs are abandoned early), or a cost of whole plans (a callable ``(plan,
            instance) -> float`` or an object with ``predict(plan, instance)``, see
            :mod:`~mapf_gym.planners.objective`), evaluated on every complete plan.
        low_level: grid low level: ``"auto"`` (default: the faster per call), ``"astar"``
            (space-time A*) or ``"sipp"`` (safe intervals); same optimal costs.
    """

    anytime = True

    def __init__(
        self,
        order: str = "random",
        max_restarts: int | None = None,
        objective: Objective = "soc",
        low_level: str = "auto",
    ):
        self.order = _check_order(order)
        self.low_level = check_low_level(low_level)
        if max_restarts is not None and max_restarts < 1:
            raise ConfigError(f"max_restarts must be >= 1, got {max_restarts}")
        self.max_restarts = max_restarts
        self.objective = objective
        self._cost = resolve_objective(objective)

    def run_iter(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> Iterator[PlanResult]:
        """Yield each improving plan; return the best one (or the failure) at the end."""
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        n = instance.num_robots
        rng = np.random.default_rng(seed)
        lower = float(sum(solver.shortest_cost(i) for i in range(n)))
        best_value, runs, best = float("inf"), 0, None
        while not timer.expired() and (self.max_restarts is None or runs < self.max_restarts):
            order = priority_order(solver, n, self.order if runs == 0 else "random", rng)
            bound = best_value if self._cost is None else float("inf")
            paths, _, _ = plan_in_order(solver, order, n, timer.deadline, bound)
            runs += 1
            if paths is None:
                continue
            stats = {**solver.stats(), "restarts": runs, "lower_bound": lower}
            result = self.result("solved", timer, model, seed, paths=paths, instance=instance,
                                 stats=stats, elapsed=timer.elapsed())  # fmt: skip
            value = result.soc if self._cost is None else plan_cost(self._cost, result.plan,
                                                                    instance)  # fmt: skip
            if value >= best_value:
                continue
            best_value, best = value, result
            result.stats["objective"] = value
            yield result
            if self._cost is None and value <= lower:
                break
        stats = {**solver.stats(), "restarts": runs, "lower_bound": lower}
        if best is None:
            final = "timeout" if timer.expired() else "failed"
            return self.result(final, timer, model, seed, stats=stats)
        best.stats = {**stats, "objective": best_value}
        best.runtime = timer.elapsed()
        return best
