"""MAPF planners behind one protocol: PP, PP with restarts, PBS, CBS, MAPF-LNS, LaCAM*.

>>> from mapf_gym.maps import GridMap, Instance
>>> from mapf_gym.planners import get
>>> inst = Instance(GridMap.from_ascii('....'), [[0, 0], [3, 0]], [[1, 0], [2, 0]])
>>> get("pp").solve(inst, time_limit=5).soc
2.0
"""

from mapf_gym.planners import cbs, lacam, lns, pbs, pp  # noqa: F401 - importing registers them
from mapf_gym.planners.base import STATUSES, Planner, PlanResult, Timer
from mapf_gym.planners.models import (
    MAPFModel,
    RotationModel,
    StandardModel,
    available_models,
    get_model,
    register_model,
)
from mapf_gym.planners.objective import CostPredictor, CostTracker, PlanCost, TrackedCost
from mapf_gym.planners.registry import available, get, register

__all__ = [
    "STATUSES",
    "CostPredictor",
    "CostTracker",
    "MAPFModel",
    "PlanCost",
    "PlanResult",
    "Planner",
    "RotationModel",
    "StandardModel",
    "Timer",
    "TrackedCost",
    "available",
    "available_models",
    "get",
    "get_model",
    "register",
    "register_model",
]
