"""MAPF planners behind one protocol: PP, PP with restarts, PBS, CBS, MAPF-LNS.

>>> from mapf_gym.maps import GridMap, Instance
>>> from mapf_gym.planners import get
>>> inst = Instance(GridMap.from_ascii('....'), [[0, 0], [3, 0]], [[1, 0], [2, 0]])
>>> get("pp").solve(inst, time_limit=5).soc
2.0
"""

import importlib

from mapf_gym.planners.base import STATUSES, Planner, PlanResult, Timer
from mapf_gym.planners.models import (
    MAPFModel,
    RotationModel,
    StandardModel,
    get_model,
    model_names,
    register_model,
)
from mapf_gym.planners.registry import available, get, register

# Importing a planner module registers it. Planners written by other helpers are optional
# until they land, so a missing module is skipped (any other import error propagates).
for _module in ("pp", "pbs", "cbs", "lns"):
    try:
        importlib.import_module(f"mapf_gym.planners.{_module}")
    except ModuleNotFoundError as _exc:
        if _exc.name != f"mapf_gym.planners.{_module}":
            raise

__all__ = [
    "STATUSES",
    "MAPFModel",
    "PlanResult",
    "Planner",
    "RotationModel",
    "StandardModel",
    "Timer",
    "available",
    "get",
    "get_model",
    "model_names",
    "register",
    "register_model",
]
