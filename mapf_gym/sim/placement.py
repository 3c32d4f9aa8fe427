"""Checks of where robots are placed on a map at reset."""

from __future__ import annotations

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap


def check_placement(grid: GridMap, cell_size: float, pos: np.ndarray, ang: np.ndarray) -> None:
    """Raise ConfigError naming the first robot placed badly.

    Args:
        grid: the map.
        cell_size: cell edge, metres.
        pos: ``[N, 2]`` disc centres, metres; each must be finite and in a free cell.
        ang: ``[N]`` headings, radians; each must be finite.
    """
    bad = ~(np.isfinite(pos).all(axis=1) & np.isfinite(ang))
    if bad.any():
        raise ConfigError(f"robot {int(np.argmax(bad))}: non-finite position or angle")
    cells = np.floor(pos / cell_size).astype(np.int64)
    inside = (cells[:, 0] >= 0) & (cells[:, 0] < grid.width)
    inside &= (cells[:, 1] >= 0) & (cells[:, 1] < grid.height)
    ok = inside.copy()
    ok[inside] = grid.free[cells[inside, 1], cells[inside, 0]]
    if not ok.all():
        i = int(np.argmin(ok))
        raise ConfigError(
            f"robot {i}: position {pos[i].tolist()} m is not in a free cell of the map"
        )
