"""Plans: types, validation and plan-file IO."""

from mapf_gym.plan.types import MODELS, Plan, RobotPath
from mapf_gym.plan.validate import ValidationReport, check_plan, occupancy_intervals, validate

__all__ = [
    "MODELS",
    "Plan",
    "RobotPath",
    "ValidationReport",
    "check_plan",
    "occupancy_intervals",
    "validate",
]
