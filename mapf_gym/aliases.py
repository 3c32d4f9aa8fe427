"""Type aliases and grid conventions shared across the package.

Conventions (used everywhere):
    * A cell is ``(x, y)``: ``x`` the column (0 = left), ``y`` the row (0 = top row of the map
      file). Cells are 1 m squares; cell ``(x, y)`` has its centre at ``(x + 0.5, y + 0.5)`` m
      in the world, with the world's y axis growing downwards as in the map file.
    * A heading is an integer in ``0..3``: 0 = north (y decreasing), 1 = east (x increasing),
      2 = south (y increasing), 3 = west (x decreasing). Turning right adds 1 (mod 4).
    * Heading ``h`` as an angle in the world frame is ``HEADING_ANGLES[h]`` radians, measured
      from the +x axis towards +y (clockwise on screen, since y grows downwards).
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np

Cell: TypeAlias = tuple[int, int]
"""A grid cell ``(x, y)``: column, row from the top."""

Heading: TypeAlias = int
"""0 = north, 1 = east, 2 = south, 3 = west."""

State: TypeAlias = tuple[int, int, int]
"""A cell with a heading ``(x, y, heading)``."""

NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3

#: Unit steps ``(dx, dy)`` per heading. Shape [4, 2].
HEADING_STEPS = np.array([[0, -1], [1, 0], [0, 1], [-1, 0]], dtype=np.int64)

#: Heading angles in radians (world frame, +x towards +y). Shape [4].
HEADING_ANGLES = np.array([-np.pi / 2, 0.0, np.pi / 2, np.pi])

HEADING_NAMES = ("north", "east", "south", "west")


def heading_of_step(dx: int, dy: int) -> Heading:
    """Return the heading of a unit 4-neighbour step ``(dx, dy)``.

    Raises:
        ValueError: if ``(dx, dy)`` is not a unit 4-neighbour step.
    """
    for h, (hx, hy) in enumerate(HEADING_STEPS.tolist()):
        if (hx, hy) == (dx, dy):
            return h
    raise ValueError(f"({dx}, {dy}) is not a unit 4-neighbour step")


def step_headings(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Headings of unit 4-neighbour steps ``(dx[i], dy[i])``, vectorised (int array).

    Anything that is not a step north, east or south maps to west (3), including staying
    in place: mask such entries with the step length.

    >>> step_headings(np.array([0, 1, 0, -1]), np.array([-1, 0, 1, 0])).tolist()
    [0, 1, 2, 3]
    """
    dx, dy = np.asarray(dx), np.asarray(dy)
    return np.select([dy < 0, dx > 0, dy > 0], [NORTH, EAST, SOUTH], WEST)


def parse_heading(value: int | str) -> Heading:
    """Parse a heading given as ``0..3`` or as a name (``north``, ``e``, ...)."""
    if isinstance(value, (int, np.integer)):
        if 0 <= int(value) <= 3:
            return int(value)
        raise ValueError(f"heading must be 0..3, got {value}")
    text = str(value).strip().lower()
    for h, name in enumerate(HEADING_NAMES):
        if text in (name, name[0]):
            return h
    if text.isdigit():
        return parse_heading(int(text))
    raise ValueError(f"unknown heading {value!r}; expected 0..3 or north/east/south/west")
