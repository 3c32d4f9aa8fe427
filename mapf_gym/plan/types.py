"""Plan types: one representation for every MAPF model.

A plan holds, per robot, a sequence of timed waypoints ``(cell, heading, time)``: the robot is
at the centre of ``cell``, facing ``heading``, at ``time``. Between two consecutive waypoints
the robot waits (same cell, same heading), turns in place (same cell, another heading) or
moves to a 4-neighbour cell. Times are timesteps for the grid models (``standard``,
``rotation``) and seconds for the ``kinodynamic`` model; in the latter a multi-cell straight
move lists every cell it passes, timed when the robot's centre passes that cell's centre.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from mapf_gym.errors import PlanFormatError

#: The MAPF models a plan can come from. ``unknown`` is used for plans read from files that
#: do not say; they are treated as standard grid plans.
MODELS = ("standard", "rotation", "kinodynamic", "unknown")


@dataclass(frozen=True, eq=False)
class RobotPath:
    """The timed waypoints of one robot.

    Attributes:
        cells: int array ``[T, 2]`` of cells (x, y).
        times: float array ``[T]``, strictly increasing, starting at 0 (timesteps or seconds).
        headings: int array ``[T]`` of headings (0 = north ... 3 = west), or ``None`` when the
            model does not track headings.
    """

    cells: np.ndarray  # [T, 2] int (x, y)
    times: np.ndarray  # [T] float, timesteps or seconds
    headings: np.ndarray | None = None  # [T] int 0..3

    def __post_init__(self) -> None:
        cells = np.array(self.cells, dtype=np.int64)
        if cells.size == 0 or cells.ndim != 2 or cells.shape[1] != 2:
            raise PlanFormatError(f"a path needs cells of shape [T>=1, 2], got {cells.shape}")
        times = np.array(self.times, dtype=np.float64).reshape(-1)
        if len(times) != len(cells):
            raise PlanFormatError(f"{len(cells)} cells but {len(times)} times")
        cells.setflags(write=False)
        times.setflags(write=False)
        object.__setattr__(self, "cells", cells)
        object.__setattr__(self, "times", times)
        if self.headings is not None:
            hd = np.array(self.headings, dtype=np.int64).reshape(-1)
            if len(hd) != len(cells):
                raise PlanFormatError(f"{len(cells)} cells but {len(hd)} headings")
            if len(hd) and (hd.min() < 0 or hd.max() > 3):
                raise PlanFormatError(f"headings must be 0..3, got {hd.min()}..{hd.max()}")
            hd.setflags(write=False)
            object.__setattr__(self, "headings", hd)

    @classmethod
    def from_cells(cls, cells: Sequence[tuple[int, int]], start_time: float = 0.0) -> RobotPath:
        """A grid path with one waypoint per timestep (``times = 0, 1, 2, ...``)."""
        return cls(
            np.asarray(cells, dtype=np.int64).reshape(-1, 2),
            start_time + np.arange(len(cells), dtype=np.float64),
        )

    def __len__(self) -> int:
        return int(len(self.times))

    @property
    def start(self) -> tuple[int, int]:
        """First cell."""
        x, y = self.cells[0].tolist()
        return x, y

    @property
    def end(self) -> tuple[int, int]:
        """Last cell."""
        x, y = self.cells[-1].tolist()
        return x, y

    @property
    def end_time(self) -> float:
        """Time of the last waypoint."""
        return float(self.times[-1])

    def cost(self) -> float:
        """Time at which the robot reaches its final cell for the last time.

        Waits at the final cell after that time do not count; a robot that never leaves its
        final cell costs 0.
        """
        away = np.any(self.cells != self.cells[-1], axis=1)
        idx = np.flatnonzero(away)
        return 0.0 if len(idx) == 0 else float(self.times[idx[-1] + 1])

    def cell_at(self, t: float) -> tuple[int, int]:
        """Cell of the last waypoint at or before time ``t`` (the final cell after the end)."""
        j = max(int(np.searchsorted(self.times, t, side="right")) - 1, 0)
        x, y = self.cells[j].tolist()
        return x, y

    def num_moves(self) -> int:
        """Number of cell-to-cell moves."""
        return int(np.any(np.diff(self.cells, axis=0) != 0, axis=1).sum())

    def to_dict(self) -> dict:
        """A JSON-ready dict: ``cells`` as [[x, y], ...], ``times``, optional ``headings``."""
        out: dict = {"cells": self.cells.tolist(), "times": self.times.tolist()}
        if self.headings is not None:
            out["headings"] = self.headings.tolist()
        return out


@dataclass(frozen=True, eq=False)
class Plan:
    """A multi-robot plan.

    Attributes:
        paths: one :class:`RobotPath` per robot, robot ``i`` at index ``i``.
        model: the MAPF model the plan was made for (see :data:`MODELS`).
        metadata: free-form facts about the plan (planner, runtime, source file, ...).
    """

    paths: tuple[RobotPath, ...]
    model: str = "standard"
    metadata: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "paths", tuple(self.paths))
        if self.model not in MODELS:
            raise PlanFormatError(f"unknown plan model {self.model!r}; expected one of {MODELS}")

    @classmethod
    def from_cell_paths(
        cls, paths: Iterable[Sequence[tuple[int, int]]], model: str = "standard"
    ) -> Plan:
        """A grid plan from per-robot cell lists, one cell per timestep."""
        return cls(tuple(RobotPath.from_cells(p) for p in paths), model=model)

    @property
    def continuous(self) -> bool:
        """True when times are seconds (kinodynamic), False when they are timesteps."""
        return self.model == "kinodynamic"

    @property
    def time_unit(self) -> str:
        """``"s"`` for continuous plans, ``"step"`` otherwise."""
        return "s" if self.continuous else "step"

    @property
    def num_robots(self) -> int:
        """Number of robots."""
        return len(self.paths)

    @property
    def has_headings(self) -> bool:
        """Whether every path carries headings."""
        return bool(self.paths) and all(p.headings is not None for p in self.paths)

    def costs(self) -> np.ndarray:
        """Per-robot path costs, float array ``[robots]`` (see :meth:`RobotPath.cost`)."""
        return np.array([p.cost() for p in self.paths], dtype=np.float64)

    @property
    def soc(self) -> float:
        """Sum of costs (timesteps, or seconds for continuous plans)."""
        return float(self.costs().sum())

    @property
    def makespan(self) -> float:
        """Largest per-robot cost."""
        return float(self.costs().max()) if self.paths else 0.0

    def __len__(self) -> int:
        return len(self.paths)

    def __getitem__(self, robot: int) -> RobotPath:
        return self.paths[robot]

    def __iter__(self):
        return iter(self.paths)
