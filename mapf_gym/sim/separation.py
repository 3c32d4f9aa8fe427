"""Minimum robot separation without O(N^2) work: a Verlet neighbour list.

The list holds every pair closer than ``horizon + skin`` at the positions where it was built
(a cell list with bins of that size, O(N)). While no robot has moved more than ``skin / 2``
since, it contains every pair closer than ``horizon`` now, so measuring only the listed
pairs gives the exact minimum whenever that minimum is below the horizon. The World checks
the displacements in the same compiled pass that reads the bodies and rebuilds the list when
a robot has moved too far (every few control steps while robots drive).
"""

from __future__ import annotations

import math

import numpy as np

from mapf_gym.sim import kernels


class NeighbourList:
    """Pairs of robots that may be closer than ``horizon`` until some robot moves ``skin/2``.

    Args:
        width: map width, metres.
        height: map height, metres.
        horizon: distance below which separations are exact, metres.
        skin: extra reach of the list, metres (default ``0.4 horizon``).

    Attributes:
        ref: ``[N, 2]`` positions at the last rebuild, metres.
        pairs: ``[capacity, 2]`` robot index pairs; the first :attr:`count` are valid.
        count: number of listed pairs.
        half_skin: ``skin / 2``, metres.
    """

    def __init__(self, width: float, height: float, horizon: float, skin: float | None = None):
        self.horizon = float(horizon)
        self.skin = 0.4 * self.horizon if skin is None else float(skin)
        self.half_skin = 0.5 * self.skin
        self.reach = self.horizon + self.skin
        self._nbx = int(math.ceil(width / self.reach)) + 2
        self._nby = int(math.ceil(height / self.reach)) + 2
        self._head = np.full(self._nbx * self._nby, -1, dtype=np.int64)
        self.reset(0)

    def reset(self, num_robots: int) -> None:
        """Size the work arrays for ``num_robots`` robots; the list is empty."""
        self._nxt = np.empty(num_robots, dtype=np.int64)
        self.pairs = np.empty((4 * num_robots + 16, 2), dtype=np.int64)
        self.count = 0
        self.ref = np.zeros((num_robots, 2))

    def rebuild(self, positions: np.ndarray) -> float:
        """Rebuild the list at ``positions`` ``[N, 2]`` (m).

        Returns:
            The smallest centre distance among the examined pairs, metres: exact when below
            the reach, ``inf`` when there are none.
        """
        self.ref = positions
        self.count = 0
        if len(positions) < 2:
            return math.inf
        while True:
            count, best = kernels.neighbour_pairs(
                positions, self.reach, self._nbx, self._nby, self._head, self._nxt, self.pairs
            )
            if count <= len(self.pairs):
                self.count = count
                return best
            self.pairs = np.empty((2 * count, 2), dtype=np.int64)
