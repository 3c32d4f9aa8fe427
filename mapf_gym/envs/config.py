"""The environments' options: one frozen, validated :class:`EnvConfig` shared by both views."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.numbers import check_int, check_non_negative
from mapf_gym.robot import RobotModel
from mapf_gym.seeding import check_seed
from mapf_gym.sim.uncertainty import Uncertainty

if TYPE_CHECKING:
    from mapf_gym.maps.instance import Instance
    from mapf_gym.planners.base import PlanResult

#: The action modes (see the env docstrings).
ACTION_MODES = ("hold", "speed", "velocity", "order")
#: Render modes every env offers; ``"human"`` is added when pygame is installed.
BASE_RENDER_MODES = ("rgb_array", "ansi")


@runtime_checkable
class PlannerLike(Protocol):
    """What the env needs of a planner (every :mod:`mapf_gym.planners` planner has it)."""

    def solve(
        self, instance: Instance, *, model: str = ..., k: float = ...,
        time_limit: float = ..., seed: int = ...,
    ) -> PlanResult:  # fmt: skip
        """Plan ``instance``; returns a :class:`~mapf_gym.planners.PlanResult`."""


@dataclass(frozen=True)
class EnvConfig:
    """Every option of :class:`~mapf_gym.envs.MAPFExecParallelEnv` (see its docstring).

    Raises:
        ConfigError: naming the first option out of range or of the wrong type.
    """

    map: str | os.PathLike | GridMap = "warehouse"
    scen: str | os.PathLike | None = None
    num_robots: int = 8
    planner: str | PlannerLike = "pp"
    model: str = "standard"
    robot: RobotModel | None = None
    uncertainty: Uncertainty | None = None
    action_mode: str = "hold"
    max_time: float | None = None
    decision_steps: int = 1
    neighbours: int = 4
    neighbour_radius: float = 4.0
    patch_radius: int = 2
    contact_penalty: float = 1.0
    remove_finished: bool = False
    stall_time: float = 60.0
    planner_time_limit: float = 10.0
    planner_options: Mapping[str, Any] = field(default_factory=dict)
    map_seed: int = 0
    data_dir: str | os.PathLike | None = None
    split_moves: bool = True
    executor_options: Mapping[str, Any] = field(default_factory=dict)
    render_mode: str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.map, (str, os.PathLike, GridMap)):
            raise ConfigError(f"map must be a name, a path or a GridMap, got {self.map!r}")
        if self.scen is not None and not isinstance(self.scen, (str, os.PathLike)):
            raise ConfigError(f"scen must be a name, a path or None, got {self.scen!r}")
        check_int("num_robots", self.num_robots, low=1)
        check_int("decision_steps", self.decision_steps, low=1)
        check_int("neighbours", self.neighbours, low=1)
        check_int("patch_radius", self.patch_radius)
        if not check_non_negative("neighbour_radius", self.neighbour_radius) > 0:
            raise ConfigError("neighbour_radius must be > 0 cells, got 0")
        check_non_negative("contact_penalty", self.contact_penalty)
        self._check_choices()
        self._check_times()
        check_seed(self.map_seed, "map_seed", generator=False)
        for name in ("planner_options", "executor_options"):
            if not isinstance(getattr(self, name), Mapping):
                raise ConfigError(f"{name} must be a dict, got {getattr(self, name)!r}")

    def _check_choices(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ConfigError(
                f"action_mode must be one of {ACTION_MODES}, got {self.action_mode!r}"
            )
        if self.robot is not None and not isinstance(self.robot, RobotModel):
            raise ConfigError(f"robot must be a RobotModel, got {type(self.robot).__name__}")
        if self.uncertainty is not None and not isinstance(self.uncertainty, Uncertainty):
            raise ConfigError(f"uncertainty must be an Uncertainty, got {self.uncertainty!r}")
        if not isinstance(self.planner, (str, PlannerLike)):
            raise ConfigError(
                f"planner must be a registered name or have a solve() method, got {self.planner!r}"
            )
        if not isinstance(self.model, str):
            raise ConfigError(f"model must be a model name, got {self.model!r}")
        for name in ("remove_finished", "split_moves"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{name} must be a bool, got {getattr(self, name)!r}")

    def _check_times(self) -> None:
        if self.max_time is not None and not check_non_negative("max_time", self.max_time) > 0:
            raise ConfigError("max_time must be > 0 s")
        if not check_non_negative("stall_time", self.stall_time) > 0:
            raise ConfigError("stall_time must be > 0 s")
        if not check_non_negative("planner_time_limit", self.planner_time_limit) > 0:
            raise ConfigError("planner_time_limit must be > 0 s")

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> EnvConfig:
        """A config from keyword arguments; an unknown keyword is a ConfigError naming it."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ConfigError(
                f"unknown env option(s) {', '.join(map(repr, unknown))}; known: {sorted(known)}"
            )
        return cls(**kwargs)
