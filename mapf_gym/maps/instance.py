"""The :class:`Instance`: a grid map with one start and goal per robot."""

from __future__ import annotations

import numbers
from collections import deque
from dataclasses import dataclass

import numpy as np

from mapf_gym.aliases import Cell
from mapf_gym.errors import ConfigError, InvalidInstanceError
from mapf_gym.maps.grid import GridMap


def _whole_numbers(values: object, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``values`` as int64 and as float64, and a mask of the entries that are not whole.

    Entries that are not finite whole numbers are 0 in the int64 array.

    Raises:
        InvalidInstanceError: if ``values`` is not a rectangular array of numbers.
    """
    try:
        arr = np.asarray(values)
    except (ValueError, TypeError) as exc:
        raise InvalidInstanceError(
            f"{what} must be a rectangular array of integers ({exc})"
        ) from None
    if arr.dtype.kind in "iu":
        ints = arr.astype(np.int64)
        return ints, ints.astype(np.float64), np.zeros(ints.shape, dtype=bool)
    if arr.size and arr.dtype.kind not in "fO":
        kind = {"b": "booleans", "U": "text", "S": "bytes"}.get(arr.dtype.kind, str(arr.dtype))
        raise InvalidInstanceError(f"{what} must be integers, got {kind}")
    try:
        num = arr.astype(np.float64)
    except (ValueError, TypeError):
        raise InvalidInstanceError(f"{what} must be integers, got non-numbers") from None
    bad = ~np.isfinite(num) | (num != np.round(num))
    ints = np.where(bad, 0.0, np.clip(num, -(2.0**62), 2.0**62)).astype(np.int64)
    return ints, num, bad


def _as_cells(cells: object, what: str) -> np.ndarray:
    arr, num, bad = _whole_numbers(cells, what)
    if arr.size == 0:
        arr = arr.reshape(0, 2)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidInstanceError(f"{what} must have shape [robots, 2], got {arr.shape}")
    if bad.any():
        i = int(np.flatnonzero(bad.any(axis=1))[0])
        x, y = (f"{v:g}" for v in num[i].tolist())
        raise InvalidInstanceError(
            f"robot {i}: {what[:-1]} ({x}, {y}) is not a cell: coordinates must be finite integers"
        )
    arr.setflags(write=False)  # astype made a copy: the caller's array stays writable
    return arr


@dataclass(frozen=True, eq=False)
class Instance:
    """A MAPF instance.

    Attributes:
        grid: the map.
        starts: int array ``[robots, 2]`` of start cells (x, y).
        goals: int array ``[robots, 2]`` of goal cells (x, y).
        start_headings: int array ``[robots]`` of start headings (0 = north ... 3 = west), or
            ``None`` when the instance does not fix them (executors then assume north).
        name: a label, e.g. ``"warehouse-10-20-10-2-1-random-1:100"``.
    """

    grid: GridMap
    starts: np.ndarray  # [robots, 2] int (x, y)
    goals: np.ndarray  # [robots, 2] int (x, y)
    start_headings: np.ndarray | None = None  # [robots] int 0..3
    name: str = ""

    def __post_init__(self) -> None:
        starts = _as_cells(self.starts, "starts")
        goals = _as_cells(self.goals, "goals")
        if len(starts) != len(goals):
            raise InvalidInstanceError(f"{len(starts)} starts but {len(goals)} goals")
        object.__setattr__(self, "starts", starts)
        object.__setattr__(self, "goals", goals)
        if self.start_headings is not None:
            hd, num, bad = (a.reshape(-1) for a in _whole_numbers(self.start_headings, "headings"))
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise InvalidInstanceError(
                    f"robot {i}: start heading {num[i]:g} is not an integer in 0..3"
                )
            if len(hd) != len(starts):
                raise InvalidInstanceError(f"{len(hd)} start headings for {len(starts)} robots")
            bad = np.nonzero((hd < 0) | (hd > 3))[0]
            if len(bad):
                raise InvalidInstanceError(
                    f"robot {int(bad[0])}: start heading {int(hd[bad[0]])} not in 0..3"
                )
            hd.setflags(write=False)
            object.__setattr__(self, "start_headings", hd)
        self._check_cells(starts, "start")
        self._check_cells(goals, "goal")

    def _check_cells(self, cells: np.ndarray, what: str) -> None:
        seen: dict[Cell, int] = {}
        for i, (x, y) in enumerate(cells.tolist()):
            if not self.grid.in_bounds(x, y):
                raise InvalidInstanceError(
                    f"robot {i}: {what} ({x}, {y}) is outside the "
                    f"{self.grid.width}x{self.grid.height} map"
                )
            if not self.grid.free[y, x]:
                raise InvalidInstanceError(f"robot {i}: {what} ({x}, {y}) is a blocked cell")
            if (x, y) in seen:
                raise InvalidInstanceError(
                    f"robots {seen[(x, y)]} and {i} share the {what} cell ({x}, {y})"
                )
            seen[(x, y)] = i

    @property
    def num_robots(self) -> int:
        """Number of robots."""
        return int(len(self.starts))

    def start(self, robot: int) -> Cell:
        """Start cell of a robot."""
        x, y = self.starts[robot].tolist()
        return x, y

    def goal(self, robot: int) -> Cell:
        """Goal cell of a robot."""
        x, y = self.goals[robot].tolist()
        return x, y

    def start_heading(self, robot: int) -> int:
        """Start heading of a robot (north when the instance does not fix it)."""
        return 0 if self.start_headings is None else int(self.start_headings[robot])

    def subset(self, num_robots: int) -> Instance:
        """The instance restricted to its first ``num_robots`` robots."""
        if not 0 <= num_robots <= self.num_robots:
            raise InvalidInstanceError(
                f"asked for {num_robots} robots, instance has {self.num_robots}"
            )
        hd = None if self.start_headings is None else self.start_headings[:num_robots]
        return Instance(self.grid, self.starts[:num_robots], self.goals[:num_robots], hd, self.name)


def random_instance(
    grid: GridMap,
    num_robots: int,
    rng: np.random.Generator,
    *,
    random_headings: bool = False,
    connected: bool = True,
) -> Instance:
    """Draw distinct random starts and distinct random goals on free cells.

    Args:
        grid: the map.
        num_robots: how many robots.
        rng: the source of randomness (e.g. ``np.random.default_rng(seed)``).
        random_headings: also draw start headings (otherwise ``None``: north).
        connected: draw every start and goal inside the largest 4-connected component, so
            that each robot's goal is reachable.

    Raises:
        ConfigError: if ``num_robots`` is not an integer >= 0 or ``rng`` is not a
            :class:`numpy.random.Generator`.
        InvalidInstanceError: if the map has fewer usable cells than robots.
    """
    if isinstance(num_robots, bool) or not isinstance(num_robots, numbers.Integral):
        raise ConfigError(f"num_robots must be an integer, got {num_robots!r}")
    if num_robots < 0:
        raise ConfigError(f"num_robots must be >= 0, got {num_robots}")
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(
            "rng must be a numpy.random.Generator, e.g. np.random.default_rng(seed); got "
            f"{type(rng).__name__} {rng!r}"
        )
    num_robots = int(num_robots)
    cells = _largest_component(grid) if connected else grid.free_cells()
    if num_robots > len(cells):
        raise InvalidInstanceError(
            f"cannot place {num_robots} robots on {len(cells)} usable cells of map {grid.name!r}"
        )
    starts = cells[rng.choice(len(cells), size=num_robots, replace=False)]
    goals = cells[rng.choice(len(cells), size=num_robots, replace=False)]
    headings = rng.integers(0, 4, size=num_robots) if random_headings else None
    return Instance(grid, starts, goals, headings, name=f"{grid.name}-random:{num_robots}")


def _largest_component(grid: GridMap) -> np.ndarray:
    """Cells ``[n, 2]`` (x, y) of the largest 4-connected free component, in row-major order."""
    table = grid.neighbour_table()
    label = np.full(grid.width * grid.height, -1, dtype=np.int64)
    best, best_size = -1, 0
    for seed in np.flatnonzero(grid.free.ravel()).tolist():
        if label[seed] >= 0:
            continue
        label[seed] = seed
        queue, size = deque([seed]), 0
        while queue:
            u = queue.popleft()
            size += 1
            for v in table[u]:
                if label[v] < 0:
                    label[v] = seed
                    queue.append(v)
        if size > best_size:
            best, best_size = seed, size
    idx = np.flatnonzero(label == best) if best >= 0 else np.zeros(0, dtype=np.int64)
    return np.stack([idx % grid.width, idx // grid.width], axis=1).astype(np.int64)
