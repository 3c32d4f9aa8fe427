"""What an anytime planner minimises: the sum of costs, or any cost of a whole plan.

``objective="soc"`` (the default of ``lns`` and ``pp-restarts``) is the sum of costs, which
the planners update incrementally. Anything else is evaluated on whole plans:

Pass it as a planner option (``get("lns", objective=...)``).

* a :class:`PlanCost`: any callable ``cost(plan, instance) -> float`` (lower is better);
* a :class:`CostPredictor`: an object with ``predict(plan, instance) -> float``, e.g. the
  AET predictor that the studies fit (the planners accept the object; they never import the
  studies package).

An objective that also has ``tracker(instance) -> CostTracker`` (:class:`TrackedCost`; the
studies' ``AETPredictor`` has one) is evaluated incrementally by ``lns``: the tracker is told
the paths of the robots each iteration changed and returns the new cost, instead of the
whole plan being evaluated again (for the AET predictor on 200 robots, a few ms instead of
60 ms per iteration; ``benchmarks/incremental_objective.py`` prints the figures). An
objective's optional ``warm_up()`` is called before the planner's clock starts (to load
compiled kernels).

>>> from mapf_gym.maps import GridMap, Instance
>>> from mapf_gym.planners import get
>>> inst = Instance(GridMap.from_ascii('.....'), [[0, 0], [4, 0]], [[2, 0], [3, 0]])
>>> makespan = lambda plan, instance: plan.makespan
>>> res = get("pp-restarts", objective=makespan, max_restarts=3).solve(inst, time_limit=5)
>>> res.stats["objective"]
2.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Protocol, TypeAlias, runtime_checkable

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan, RobotPath


@runtime_checkable
class PlanCost(Protocol):
    """A cost of a whole plan (lower is better), e.g. predicted execution time in seconds."""

    def __call__(self, plan: Plan, instance: Instance) -> float:
        """The cost of ``plan`` on ``instance``."""
        ...


@runtime_checkable
class CostPredictor(Protocol):
    """A fitted model predicting a plan's cost, e.g. its average execution time (s)."""

    def predict(self, plan: Plan, instance: Instance) -> float:
        """The predicted cost of ``plan`` on ``instance``."""
        ...


@runtime_checkable
class CostTracker(Protocol):
    """A plan cost kept up to date while robots' paths change (one per planner run)."""

    def update(self, paths: Mapping[int, RobotPath]) -> None:
        """Set (or replace) the paths of some robots, ``{robot: RobotPath}``."""
        ...

    def value(self) -> float:
        """The cost of the current plan (every robot's path set)."""
        ...


@runtime_checkable
class TrackedCost(Protocol):
    """An objective that can be evaluated incrementally on one instance."""

    def tracker(self, instance: Instance) -> CostTracker:
        """A new tracker of this cost on ``instance``, no path set yet."""
        ...


#: What ``objective=`` accepts: ``"soc"``, a :class:`PlanCost` or a :class:`CostPredictor`.
Objective: TypeAlias = "str | PlanCost | CostPredictor"


class _Predicted:
    """A :class:`CostPredictor` seen as a :class:`PlanCost`."""

    def __init__(self, predictor: CostPredictor):
        self.predictor = predictor

    def __call__(self, plan: Plan, instance: Instance) -> float:
        return self.predictor.predict(plan, instance)


def resolve_objective(objective: Objective) -> PlanCost | None:
    """The plan cost to minimise, or ``None`` for the sum of costs (``"soc"``).

    Raises:
        ConfigError: for an unknown name or an object that is neither callable nor has a
            ``predict`` method.
    """
    if isinstance(objective, str):
        if objective == "soc":
            return None
        raise ConfigError(
            f"unknown objective {objective!r}; expected 'soc', a callable (plan, instance) -> "
            "cost, or an object with predict(plan, instance)"
        )
    if callable(getattr(objective, "predict", None)):
        return _Predicted(objective)  # type: ignore[arg-type]
    if callable(objective):
        return objective
    raise ConfigError(
        f"objective must be 'soc', a callable (plan, instance) -> cost or an object with "
        f"predict(plan, instance), got {type(objective).__name__}"
    )


def objective_tracker(objective: Objective, instance: Instance) -> CostTracker | None:
    """The objective's incremental tracker on ``instance``, or ``None`` when it has none."""
    make = getattr(objective, "tracker", None)
    return make(instance) if callable(make) else None


def plan_cost(cost: PlanCost, plan: Plan, instance: Instance) -> float:
    """``cost(plan, instance)`` as a float, checked to be a finite number.

    Raises:
        ConfigError: when the objective returns something else (naming it and the value).
    """
    return finite_cost(cost(plan, instance), cost)


def finite_cost(value: object, source: object) -> float:
    """An objective's ``value`` as a float, checked to be one finite number.

    Raises:
        ConfigError: naming ``source`` (the objective) and the value otherwise.
    """
    try:
        out = (
            float(np.asarray(value, dtype=np.float64).reshape(-1)[0])
            if np.size(value) == 1
            else None
        )
    except (TypeError, ValueError):
        out = None
    if out is None or not math.isfinite(out):
        raise ConfigError(f"objective {source!r} returned {value!r}; expected one finite number")
    return out
