"""Wall geometry: blocked grid cells merged into few axis-aligned rectangles.

A warehouse map has thousands of blocked cells; one static box per cell would make pymunk's
broad phase (and every robot near a wall) pay for each. Merging horizontal runs of blocked
cells and then stacking identical runs of consecutive rows gives a handful of rectangles with
exactly the same union, so contacts against walls are the same and far cheaper.
"""

from __future__ import annotations

import numpy as np

from mapf_gym.maps.grid import GridMap


def blocked_rectangles(grid: GridMap) -> np.ndarray:
    """Cover the blocked cells of ``grid`` with disjoint rectangles.

    Args:
        grid: the occupancy grid.

    Returns:
        int array ``[R, 4]`` of ``(x0, y0, x1, y1)`` in cells, half-open: the rectangle covers
        cells ``x0 <= x < x1``, ``y0 <= y < y1``. Their union is exactly the blocked cells.

    Example:
        >>> g = GridMap.from_ascii('''
        ... @@.
        ... @@.
        ... ..@''')
        >>> blocked_rectangles(g).tolist()
        [[0, 0, 2, 2], [2, 2, 3, 3]]
    """
    blocked = ~grid.free
    rects: list[tuple[int, int, int, int]] = []
    open_runs: dict[tuple[int, int], int] = {}  # (x0, x1) -> first row
    for y in range(grid.height + 1):
        runs = _row_runs(blocked[y]) if y < grid.height else set()
        for run in list(open_runs):
            if run not in runs:
                rects.append((run[0], open_runs.pop(run), run[1], y))
        for run in runs:
            open_runs.setdefault(run, y)
    rects.sort(key=lambda r: (r[1], r[0]))
    return np.array(rects, dtype=np.int64).reshape(-1, 4)


def _row_runs(row: np.ndarray) -> set[tuple[int, int]]:
    """Maximal runs ``(x0, x1)`` (half-open) of True in a 1-D bool array."""
    padded = np.concatenate(([False], row, [False])).astype(np.int8)
    edges = np.flatnonzero(np.diff(padded))
    return {(int(a), int(b)) for a, b in zip(edges[0::2], edges[1::2])}


def border_rectangles(width: int, height: int, thickness: int = 1) -> np.ndarray:
    """Four rectangles (cells, half-open ``x0, y0, x1, y1``) enclosing a ``width x height`` map.

    The map's outside counts as wall, so robots cannot leave it.
    """
    t = int(thickness)
    return np.array(
        [
            (-t, -t, width + t, 0),
            (-t, height, width + t, height + t),
            (-t, 0, 0, height),
            (width, 0, width + t, height),
        ],
        dtype=np.int64,
    )
