"""Plans: types, validation and plan-file IO."""

from mapf_gym.plan.io import (
    FORMATS,
    detect_format,
    format_plan,
    parse_plan,
    read_plan,
    write_plan,
)
from mapf_gym.plan.types import MODELS, Plan, RobotPath
from mapf_gym.plan.validate import ValidationReport, check_plan, occupancy_intervals, validate

__all__ = [
    "FORMATS",
    "MODELS",
    "Plan",
    "RobotPath",
    "ValidationReport",
    "check_plan",
    "detect_format",
    "format_plan",
    "occupancy_intervals",
    "parse_plan",
    "read_plan",
    "validate",
    "write_plan",
]
