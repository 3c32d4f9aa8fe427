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
keeping the lowest sum of costs; it yields every improvement and stops early when the plan's
sum of costs equals the lower bound (the sum of shortest distances).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.models import MAPFModel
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


def unreachable_robot(
    solver: SingleAgentSolver, num_robots: int, timer: Timer | None = None
) -> int | None:
    """The first robot whose goal cannot be reached from its start at all, or ``None``.

    Returns -1 when ``timer`` expires before every robot was checked.
    """
    for i in range(num_robots):
        if timer is not None and i % 16 == 0 and timer.expired():
            return -1
        if not np.isfinite(solver.shortest_cost(i)):
            return i
    return None


def reachability_result(
    planner: Planner,
    solver: SingleAgentSolver,
    instance: Instance,
    model: MAPFModel,
    timer: Timer,
    seed: int,
) -> PlanResult | None:
    """The early result of a planner when some goal can never be reached, else ``None``.

    Status ``infeasible`` (the robot in ``stats["unreachable_robot"]``), or ``timeout`` when
    the time limit expired before every robot was checked.
    """
    bad = unreachable_robot(solver, instance.num_robots, timer)
    if bad == -1:
        return planner.result("timeout", timer, model, seed, stats=solver.stats())
    if bad is not None:
        stats = {**solver.stats(), "unreachable_robot": bad}
        return planner.result("infeasible", timer, model, seed, stats=stats)
    return None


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
    """

    anytime = False

    def __init__(self, order: str = "random"):
        self.order = _check_order(order)

    def run(self, instance: Instance, model: MAPFModel, timer: Timer, seed: int) -> PlanResult:
        """Plan every robot in one priority order."""
        solver = model.solver(instance)
        n = instance.num_robots
        early = reachability_result(self, solver, instance, model, timer, seed)
        if early is not None:
            return early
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
    """

    anytime = True

    def __init__(self, order: str = "random", max_restarts: int | None = None):
        self.order = _check_order(order)
        if max_restarts is not None and max_restarts < 1:
            raise ConfigError(f"max_restarts must be >= 1, got {max_restarts}")
        self.max_restarts = max_restarts

    def run_iter(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> Iterator[PlanResult]:
        """Yield each improving plan; return the best one (or the failure) at the end."""
        solver = model.solver(instance)
        n = instance.num_robots
        early = reachability_result(self, solver, instance, model, timer, seed)
        if early is not None:
            return early
        rng = np.random.default_rng(seed)
        lower = float(sum(solver.shortest_cost(i) for i in range(n)))
        best: list[Any] | None = None
        best_soc, runs, best_result = float("inf"), 0, None
        while not timer.expired() and (self.max_restarts is None or runs < self.max_restarts):
            order = priority_order(solver, n, self.order if runs == 0 else "random", rng)
            paths, _, _ = plan_in_order(solver, order, n, timer.deadline, best_soc)
            runs += 1
            if paths is None:
                continue
            soc = float(sum(p.cost for p in paths))
            best, best_soc = paths, soc
            stats = {**solver.stats(), "restarts": runs, "lower_bound": lower}
            best_result = self.result(
                "solved",
                timer,
                model,
                seed,
                paths=best,
                instance=instance,
                stats=stats,
                elapsed=timer.elapsed(),
            )
            yield best_result
            if soc <= lower:
                break
        stats = {**solver.stats(), "restarts": runs, "lower_bound": lower}
        if best is None:
            final = "timeout" if timer.expired() else "failed"
            return self.result(final, timer, model, seed, stats=stats)
        assert best_result is not None
        return self.result("solved", timer, model, seed, paths=best, instance=instance,
                           stats=stats, elapsed=best_result.elapsed)  # fmt: skip
