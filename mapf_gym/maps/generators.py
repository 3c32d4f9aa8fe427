"""Generators for the MovingAI MAPF map families: empty, random, room, maze and warehouse.

Each family is generated from the parameters in its benchmark name (cells are 1 m squares,
so every size below is both a cell count and a length in metres):

* ``empty-W-H``: no obstacles. ``generate_map("empty-32-32")`` equals the benchmark file.
* ``random-W-H-P``: ``floor(P% * W * H)`` obstacle cells drawn uniformly at random, skipping
  any cell whose blocking would split the free space (so the free space stays 4-connected,
  as in the benchmark maps).
* ``room-W-H-S``: a lattice of one-cell walls every ``S`` cells (rooms of ``S - 1`` by
  ``S - 1`` cells), cropped to ``W x H``. Each wall segment between two lattice posts gets,
  with probability 0.75, two door cells drawn with replacement; closed segments are then
  opened until every room is reachable.
* ``maze-W-H-C``: a perfect maze (a random spanning tree, by randomised depth-first search)
  of corridors ``C`` cells wide separated by one-cell walls, cropped to ``W x H``.
* ``warehouse-A-B-L-D-G``: ``A`` columns by ``B`` rows of shelf blocks ``L`` cells long and
  ``D`` cells deep, separated by aisles ``G`` cells wide, with open side areas
  ``A * L / 4`` cells wide left and right and a one-cell border.
  ``generate_map("warehouse-10-20-10-2-1")`` equals the benchmark file.

Every random choice flows from the ``np.random.Generator`` passed in. Building a map from
its benchmark name is :func:`mapf_gym.maps.generate.generate_map`.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap

_STEPS = ((0, -1), (1, 0), (0, 1), (-1, 0))
# The 8 cells around a cell in cyclic order (N, NE, E, SE, S, SW, W, NW); even = 4-neighbour.
_RING = ((0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1))


def _positive(value: int, what: str) -> int:
    if int(value) != value or value <= 0:
        raise ConfigError(f"{what} must be a positive integer, got {value!r}")
    return int(value)


def empty_map(width: int, height: int, name: str | None = None) -> GridMap:
    """A ``width x height`` map without obstacles (named ``empty-W-H`` by default).

    >>> empty_map(4, 3).num_free
    12
    """
    w, h = _positive(width, "width"), _positive(height, "height")
    return GridMap(np.ones((h, w), dtype=bool), name=name or f"empty-{w}-{h}")


def random_map(
    width: int,
    height: int,
    obstacle_percent: float,
    rng: np.random.Generator,
    *,
    connected: bool = True,
    name: str | None = None,
) -> GridMap:
    """A map with ``floor(obstacle_percent% * width * height)`` random obstacle cells.

    Args:
        width: columns.
        height: rows.
        obstacle_percent: share of blocked cells in percent (0 <= p < 100).
        rng: the source of randomness.
        connected: skip candidate cells whose blocking would disconnect the free space, so
            the free space stays one 4-connected component (as in the benchmark maps).
            With ``False`` cells are drawn without that check.
        name: the map's name (default ``random-W-H-P``).

    Raises:
        ConfigError: on bad sizes, or if the obstacles cannot all be placed while keeping
            the free space connected.
    """
    w, h = _positive(width, "width"), _positive(height, "height")
    if not 0 <= obstacle_percent < 100:
        raise ConfigError(f"obstacle_percent must be in [0, 100), got {obstacle_percent}")
    target = int(math.floor(obstacle_percent * w * h / 100 + 1e-9))
    free = np.ones((h, w), dtype=bool)
    order = rng.permutation(w * h)
    if not connected:
        free.ravel()[order[:target]] = False
    else:
        placed = 0
        for flat in order.tolist():
            if placed == target:
                break
            y, x = divmod(flat, w)
            if _can_block(free, x, y):
                free[y, x] = False
                placed += 1
        if placed < target:
            raise ConfigError(
                f"could place only {placed} of {target} obstacles on a {w}x{h} map while "
                "keeping the free space connected; lower obstacle_percent or pass connected=False"
            )
    pct = f"{obstacle_percent:g}"
    return GridMap(free, name=name or f"random-{w}-{h}-{pct}")


def _can_block(free: np.ndarray, x: int, y: int) -> bool:
    """Whether blocking free cell ``(x, y)`` keeps its free 4-neighbours connected."""
    h, w = free.shape

    def is_free(cx: int, cy: int) -> bool:
        return 0 <= cx < w and 0 <= cy < h and bool(free[cy, cx])

    ring = [is_free(x + dx, y + dy) for dx, dy in _RING]
    nbrs = [i for i in range(0, 8, 2) if ring[i]]
    if len(nbrs) <= 1:
        return True
    # Fast local test: all free 4-neighbours in one cyclic run of free ring cells.
    if not all(ring):
        start = ring.index(False)
        runs, current = [], -1
        for k in range(1, 9):
            i = (start + k) % 8
            if ring[i]:
                if current < 0:
                    current = len(runs)
                    runs.append([])
                runs[current].append(i)
            else:
                current = -1
        if any(all(n in run for n in nbrs) for run in runs):
            return True
    else:
        return True
    # Slow test: breadth-first search from one neighbour, stopping once all are reached.
    targets = {(x + _RING[i][0], y + _RING[i][1]) for i in nbrs}
    first = targets.pop()
    seen = {first, (x, y)}
    queue = deque([first])
    while queue and targets:
        cx, cy = queue.popleft()
        for dx, dy in _STEPS:
            n = (cx + dx, cy + dy)
            if n not in seen and is_free(*n):
                seen.add(n)
                targets.discard(n)
                queue.append(n)
    return not targets


def room_map(
    width: int,
    height: int,
    room_size: int,
    rng: np.random.Generator,
    *,
    door_prob: float = 0.75,
    doors_per_wall: int = 2,
    name: str | None = None,
) -> GridMap:
    """Rooms on a lattice of one-cell walls every ``room_size`` cells, cropped to the map.

    Walls are the rows and columns whose index is a multiple of ``room_size`` (so rooms are
    ``room_size - 1`` cells wide, and row/column 0 is a wall). Every wall segment between two
    lattice posts (also on the top/left border, as in the benchmark maps) gets, with
    probability ``door_prob``, ``doors_per_wall`` door cells drawn with replacement. Closed
    segments between rooms are then opened in random order until every room is reachable.

    Raises:
        ConfigError: on bad sizes or probabilities.
    """
    w, h = _positive(width, "width"), _positive(height, "height")
    s = _positive(room_size, "room_size")
    if s < 2:
        raise ConfigError(f"room_size must be at least 2 (room plus wall), got {s}")
    if not 0.0 <= door_prob <= 1.0:
        raise ConfigError(f"door_prob must be in [0, 1], got {door_prob}")
    doors = _positive(doors_per_wall, "doors_per_wall")
    free = np.ones((h, w), dtype=bool)
    free[::s, :] = False
    free[:, ::s] = False
    nx, ny = -(-(w - 1) // s), -(-(h - 1) // s)  # rooms per row / column
    # Segments: (cells [k, 2] as (x, y), room a, room b) with rooms as flat ids or -1.
    segments: list[tuple[np.ndarray, int, int]] = []
    for wy in range(0, h, s):
        j = wy // s
        for i in range(nx):
            xs = np.arange(i * s + 1, min(i * s + s, w))
            cells = np.stack([xs, np.full_like(xs, wy)], axis=1)
            above = (j - 1) * nx + i if j >= 1 else -1
            below = j * nx + i if j < ny else -1
            segments.append((cells, above, below))
    for wx in range(0, w, s):
        i = wx // s
        for j in range(ny):
            ys = np.arange(j * s + 1, min(j * s + s, h))
            cells = np.stack([np.full_like(ys, wx), ys], axis=1)
            left = j * nx + i - 1 if i >= 1 else -1
            right = j * nx + i if i < nx else -1
            segments.append((cells, left, right))
    parent = list(range(nx * ny))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def open_doors(cells: np.ndarray) -> None:
        picks = rng.integers(0, len(cells), size=doors)
        free[cells[picks, 1], cells[picks, 0]] = True

    closed = []
    for k, (cells, a, b) in enumerate(segments):
        if rng.random() < door_prob:
            open_doors(cells)
            if a >= 0 and b >= 0:
                parent[find(a)] = find(b)
        elif a >= 0 and b >= 0:
            closed.append(k)
    for k in rng.permutation(len(closed)).tolist():
        cells, a, b = segments[closed[k]]
        if find(a) != find(b):
            open_doors(cells)
            parent[find(a)] = find(b)
    return GridMap(free, name=name or f"room-{w}-{h}-{s}")


def maze_map(
    width: int,
    height: int,
    corridor_width: int,
    rng: np.random.Generator,
    *,
    wall_width: int = 1,
    name: str | None = None,
) -> GridMap:
    """A perfect maze of ``corridor_width``-wide corridors, cropped to ``width x height``.

    The maze cells are ``corridor_width`` squares separated by ``wall_width`` walls, with a
    wall along the top and left edges; cells cut by the right/bottom edges are kept (cropped)
    as in the benchmark maps. The passages form a random spanning tree of the cells
    (randomised depth-first search), so the free space is connected and has no loops.

    Raises:
        ConfigError: on bad sizes.
    """
    w, h = _positive(width, "width"), _positive(height, "height")
    c, t = _positive(corridor_width, "corridor_width"), _positive(wall_width, "wall_width")
    if w <= t or h <= t:
        raise ConfigError(f"a {w}x{h} map has no room for corridors inside {t}-cell walls")
    p = c + t
    nx, ny = -(-(w - t) // p), -(-(h - t) // p)
    big = np.zeros((t + ny * p, t + nx * p), dtype=bool)
    for j in range(ny):
        for i in range(nx):
            big[t + j * p : t + j * p + c, t + i * p : t + i * p + c] = True
    visited = np.zeros((ny, nx), dtype=bool)
    start = int(rng.integers(nx * ny))
    stack = [(start % nx, start // nx)]
    visited[start // nx, start % nx] = True
    while stack:
        i, j = stack[-1]
        options = [
            (i + di, j + dj)
            for di, dj in _STEPS
            if 0 <= i + di < nx and 0 <= j + dj < ny and not visited[j + dj, i + di]
        ]
        if not options:
            stack.pop()
            continue
        ni, nj = options[int(rng.integers(len(options)))]
        visited[nj, ni] = True
        x0, y0 = t + min(i, ni) * p, t + min(j, nj) * p
        if ni != i:  # open the wall strip between horizontally adjacent cells
            big[y0 : y0 + c, x0 + c : x0 + p] = True
        else:
            big[y0 + c : y0 + p, x0 : x0 + c] = True
        stack.append((ni, nj))
    return GridMap(big[:h, :w], name=name or f"maze-{w}-{h}-{c}")


def warehouse_map(
    shelf_columns: int,
    shelf_rows: int,
    shelf_length: int,
    shelf_depth: int,
    aisle_width: int,
    *,
    side_margin: int | None = None,
    name: str | None = None,
) -> GridMap:
    """A warehouse: a grid of shelf blocks with aisles, open side areas and a border.

    Layout from left to right: a one-cell border, an open side area of ``side_margin`` cells
    (default ``shelf_columns * shelf_length // 4``), ``shelf_columns`` shelf blocks
    ``shelf_length`` cells long separated by ``aisle_width`` cells, the other side area and
    border. From top to bottom: border, an aisle, ``shelf_rows`` blocks ``shelf_depth`` deep
    separated by aisles, an aisle, border. ``warehouse_map(10, 20, 10, 2, 1)`` is the
    161 x 63 benchmark map ``warehouse-10-20-10-2-1``.

    >>> g = warehouse_map(10, 20, 10, 2, 1)
    >>> (g.width, g.height, g.num_free)
    (161, 63, 5699)

    Raises:
        ConfigError: on bad sizes.
    """
    cols, rows = _positive(shelf_columns, "shelf_columns"), _positive(shelf_rows, "shelf_rows")
    length, depth = _positive(shelf_length, "shelf_length"), _positive(shelf_depth, "shelf_depth")
    aisle = _positive(aisle_width, "aisle_width")
    margin = cols * length // 4 if side_margin is None else int(side_margin)
    if margin < 0:
        raise ConfigError(f"side_margin must be >= 0, got {side_margin}")
    w = 2 + 2 * margin + cols * length + (cols - 1) * aisle
    h = 2 + 2 * aisle + rows * depth + (rows - 1) * aisle
    free = np.zeros((h, w), dtype=bool)
    free[1:-1, 1:-1] = True
    for r in range(rows):
        y0 = 1 + aisle + r * (depth + aisle)
        for k in range(cols):
            x0 = 1 + margin + k * (length + aisle)
            free[y0 : y0 + depth, x0 : x0 + length] = False
    label = f"warehouse-{cols}-{rows}-{length}-{depth}-{aisle}"
    return GridMap(free, name=name or label)
