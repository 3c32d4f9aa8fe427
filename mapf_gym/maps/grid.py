"""The :class:`GridMap`: a 4-connected occupancy grid of 1 m cells."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mapf_gym.aliases import HEADING_STEPS, Cell
from mapf_gym.errors import MapFormatError

#: Characters that mark a passable cell in MovingAI maps.
PASSABLE_CHARS = frozenset(".GS")
#: Characters that mark a blocked cell in MovingAI maps (for MAPF).
BLOCKED_CHARS = frozenset("@OTW")


@dataclass(frozen=True, eq=False)
class GridMap:
    """An occupancy grid.

    Attributes:
        free: boolean array of shape ``[height, width]``, indexed ``[y, x]``; True = passable.
            Stored read-only.
        name: the map's name (e.g. ``"warehouse-10-20-10-2-1"``), empty if unknown.
        cell_size: side of one cell in metres (MovingAI maps use 1.0).
    """

    free: np.ndarray  # [height, width] bool
    name: str = ""
    cell_size: float = 1.0
    _neighbours: list[list[int]] | None = field(default=None, repr=False, compare=False)
    _neighbour_array: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        arr = np.array(self.free, dtype=bool, copy=True)
        if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
            raise MapFormatError(f"grid must be a non-empty 2-D array, got shape {arr.shape}")
        arr.setflags(write=False)
        object.__setattr__(self, "free", arr)

    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.free.shape[0])

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.free.shape[1])

    @property
    def num_free(self) -> int:
        """Number of passable cells."""
        return int(self.free.sum())

    def in_bounds(self, x: int, y: int) -> bool:
        """Whether ``(x, y)`` lies on the grid."""
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, x: int, y: int) -> bool:
        """Whether ``(x, y)`` lies on the grid and is passable."""
        return self.in_bounds(x, y) and bool(self.free[y, x])

    def index(self, x: int, y: int) -> int:
        """Flat index ``y * width + x`` of a cell."""
        return y * self.width + x

    def cell(self, index: int) -> Cell:
        """Cell ``(x, y)`` of a flat index."""
        return index % self.width, index // self.width

    def neighbours(self, x: int, y: int) -> list[Cell]:
        """Passable 4-neighbours of ``(x, y)`` in heading order (N, E, S, W)."""
        out = []
        for dx, dy in HEADING_STEPS.tolist():
            if self.is_free(x + dx, y + dy):
                out.append((x + dx, y + dy))
        return out

    def neighbour_array(self) -> np.ndarray:
        """Flat neighbour table, read-only int32 ``[cells, 4]`` (cached).

        Per flat cell index, the flat index of its passable neighbour in each heading
        (N, E, S, W), or -1. Blocked cells have no neighbours, and no free cell lists a
        blocked one.

        >>> GridMap.from_ascii(".." + chr(10) + ".@").neighbour_array().tolist()
        [[-1, 1, 2, -1], [-1, -1, -1, 0], [0, -1, -1, -1], [-1, -1, -1, -1]]
        """
        if self._neighbour_array is None:
            w, h, free = self.width, self.height, self.free
            out = np.full((h, w, 4), -1, dtype=np.int32)
            idx = np.arange(w * h, dtype=np.int32).reshape(h, w)
            out[1:, :, 0] = np.where(free[:-1, :], idx[:-1, :], -1)  # north: y - 1
            out[:, :-1, 1] = np.where(free[:, 1:], idx[:, 1:], -1)  # east: x + 1
            out[:-1, :, 2] = np.where(free[1:, :], idx[1:, :], -1)  # south: y + 1
            out[:, 1:, 3] = np.where(free[:, :-1], idx[:, :-1], -1)  # west: x - 1
            out[~free] = -1
            table = out.reshape(w * h, 4)
            table.setflags(write=False)
            object.__setattr__(self, "_neighbour_array", table)
        assert self._neighbour_array is not None
        return self._neighbour_array

    def neighbour_table(self) -> list[list[int]]:
        """Per flat cell index, the flat indices of its passable 4-neighbours (cached).

        In heading order (N, E, S, W), as Python lists: the rows of :meth:`neighbour_array`.
        """
        if self._neighbours is None:
            rows = self.neighbour_array().tolist()
            object.__setattr__(self, "_neighbours", [[v for v in r if v >= 0] for r in rows])
        assert self._neighbours is not None
        return self._neighbours

    def free_cells(self) -> np.ndarray:
        """All passable cells as an int array of shape ``[num_free, 2]`` with columns (x, y)."""
        ys, xs = np.nonzero(self.free)
        return np.stack([xs, ys], axis=1).astype(np.int64)

    def to_ascii(self, free_char: str = ".", blocked_char: str = "@") -> str:
        """Rows of the grid as text, top row first, one line per row."""
        chars = np.where(self.free, free_char, blocked_char)
        return "\n".join("".join(row) for row in chars)

    @classmethod
    def from_ascii(cls, text: str, name: str = "") -> GridMap:
        """Build a grid from rows of MovingAI characters (``.`` free, ``@``/``T``/... blocked).

        Leading/trailing blank lines and surrounding whitespace of each row are ignored.

        Raises:
            MapFormatError: on ragged rows or unknown characters (naming the row).
        """
        rows = [r.strip() for r in text.strip("\n").splitlines() if r.strip()]
        if not rows:
            raise MapFormatError("empty ASCII map")
        width = len(rows[0])
        free = np.zeros((len(rows), width), dtype=bool)
        for y, row in enumerate(rows):
            if len(row) != width:
                raise MapFormatError(
                    f"row {y} has {len(row)} characters, expected {width}", line=y + 1
                )
            for x, ch in enumerate(row):
                if ch in PASSABLE_CHARS:
                    free[y, x] = True
                elif ch not in BLOCKED_CHARS:
                    raise MapFormatError(f"unknown map character {ch!r} at x={x}", line=y + 1)
        return cls(free=free, name=name)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return self.free.shape == other.free.shape and bool(np.array_equal(self.free, other.free))

    def __hash__(self) -> int:
        return hash((self.free.shape, self.free.tobytes()))
