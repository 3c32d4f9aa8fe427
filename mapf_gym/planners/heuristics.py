"""Exact distance-to-goal tables (the low level's heuristic), by BFS over the state graph.

Two graphs are supported, both over the flat cell index ``y * width + x``:

* the cell graph (standard model): one state per cell, unit-cost moves to 4-neighbours;
* the (cell, heading) graph (rotation model): state ``cell * 4 + heading``, unit-cost forward
  move along the heading and unit-cost 90 degree turns.

Distances are in timesteps; unreachable states hold :data:`UNREACHABLE`. Tables are cached per
goal by :class:`DistanceCache`, so planners that replan one robot many times pay the BFS once.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from mapf_gym.maps.grid import GridMap

#: Distance stored for states from which the goal cannot be reached.
UNREACHABLE = np.int32(2**30)


@nb.njit(cache=True)
def _bfs_cells(nbr: np.ndarray, goal: int) -> np.ndarray:
    n = nbr.shape[0]
    dist = np.full(n, UNREACHABLE, dtype=np.int32)
    queue = np.empty(n, dtype=np.int32)
    dist[goal] = 0
    queue[0] = goal
    head, tail = 0, 1
    while head < tail:
        u = queue[head]
        head += 1
        du = dist[u] + 1
        for d in range(4):
            v = nbr[u, d]
            if v >= 0 and dist[v] > du:
                dist[v] = du
                queue[tail] = v
                tail += 1
    return dist


@nb.njit(cache=True)
def _bfs_rotation(nbr: np.ndarray, goal: int) -> np.ndarray:
    """Reverse BFS from every heading at the goal cell over (cell, heading) states."""
    n = nbr.shape[0] * 4
    dist = np.full(n, UNREACHABLE, dtype=np.int32)
    queue = np.empty(n, dtype=np.int32)
    tail = 0
    for h in range(4):
        dist[goal * 4 + h] = 0
        queue[tail] = goal * 4 + h
        tail += 1
    head = 0
    while head < tail:
        s = queue[head]
        head += 1
        c = s // 4
        h = s % 4
        ds = dist[s] + 1
        # predecessors by a turn (turns are reversible): (c, h +- 1)
        for p in (c * 4 + (h + 1) % 4, c * 4 + (h + 3) % 4):
            if dist[p] > ds:
                dist[p] = ds
                queue[tail] = p
                tail += 1
        # predecessor by a forward move: the cell behind, facing h
        b = nbr[c, (h + 2) % 4]
        if b >= 0:
            p = b * 4 + h
            if dist[p] > ds:
                dist[p] = ds
                queue[tail] = p
                tail += 1
    return dist


@nb.njit(cache=True)
def moves_and_stay(nbr: np.ndarray, here: int, out: np.ndarray) -> int:  # pragma: no cover
    """The cells a robot at ``here`` may take next: its neighbours, then ``here`` (the wait).

    Args:
        nbr: int ``[cells, 4]`` neighbour table (``-1``: no neighbour), as
            :meth:`~mapf_gym.maps.grid.GridMap.neighbour_array`.
        here: the robot's cell (flat index).
        out: int array of at least five slots; the cells are written to its front.

    Returns:
        How many cells were written (1 to 5).
    """
    m = 0
    for d in range(4):
        v = nbr[here, d]
        if v >= 0:
            out[m] = v
            m += 1
    out[m] = here
    return m + 1


def cell_distances(nbr: np.ndarray, goal: int) -> np.ndarray:
    """BFS distances (timesteps) from every cell to ``goal`` (flat index); int32 ``[cells]``."""
    return _bfs_cells(nbr, int(goal))


def rotation_distances(nbr: np.ndarray, goal: int) -> np.ndarray:
    """Distances from every ``cell * 4 + heading`` state to the goal cell (any heading).

    Returns:
        int32 ``[cells * 4]``; a reversal costs two turns.
    """
    return _bfs_rotation(nbr, int(goal))


class DistanceCache:
    """Per-goal distance tables for one grid, computed on first use.

    Args:
        grid: the map.
        headings: 1 for the cell graph, 4 for the (cell, heading) graph.

    >>> g = GridMap.from_ascii('...')
    >>> DistanceCache(g).get(2).tolist()
    [2, 1, 0]
    >>> DistanceCache(g, headings=4).distance(0 * 4 + 1, 2)  # cell 0 facing east
    2
    """

    def __init__(self, grid: GridMap, headings: int = 1):
        if headings not in (1, 4):
            raise ValueError(f"headings must be 1 or 4, got {headings}")
        self.grid = grid
        self.headings = headings
        self.nbr = grid.neighbour_array()
        self._tables: dict[int, np.ndarray] = {}

    def get(self, goal: int) -> np.ndarray:
        """The distance table to ``goal`` (flat cell index), int32, read-only."""
        table = self._tables.get(goal)
        if table is None:
            fn = _bfs_cells if self.headings == 1 else _bfs_rotation
            table = fn(self.nbr, int(goal))
            table.setflags(write=False)
            self._tables[goal] = table
        return table

    def distance(self, state: int, goal: int) -> int:
        """Distance from ``state`` (cell, or ``cell * 4 + heading``) to ``goal``."""
        return int(self.get(goal)[state])
