"""Colours shared by the frame renderer, the GIF export and the HTML replay.

Every renderer colours robot ``i`` with ``robot_colors(n)[i]`` so a robot looks the same in
an ``rgb_array`` frame, a GIF and the browser replay.
"""

from __future__ import annotations

import numpy as np

from mapf_gym.errors import ConfigError

#: Passable cells.
FREE_RGB = (246, 246, 244)
#: Thin lines between passable cells (drawn when cells are at least 6 px wide).
GRID_RGB = (224, 224, 220)
#: Blocked cells.
BLOCKED_RGB = (46, 50, 58)
#: Heading line of a robot that has not finished.
HEADING_RGB = (20, 20, 20)
#: Heading line of a finished robot.
FINISHED_HEADING_RGB = (150, 150, 150)
#: How far a finished robot's fill is blended towards :data:`FREE_RGB` (0 = unchanged).
FINISHED_FADE = 0.65
#: How far a goal marker's colour is blended towards :data:`FREE_RGB`.
GOAL_FADE = 0.45
#: Outline darkening factor (outline = fill * OUTLINE_SHADE).
OUTLINE_SHADE = 0.55

_GOLDEN = 0.618033988749895


def hsv_to_rgb(h: np.ndarray, s: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Convert HSV arrays (each in ``[0, 1]``, same shape) to an RGB uint8 array ``[..., 3]``."""
    h = np.asarray(h, dtype=np.float64) % 1.0
    s = np.asarray(s, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    i = np.floor(h * 6.0).astype(np.int64) % 6
    f = h * 6.0 - np.floor(h * 6.0)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    table = np.stack(
        [
            np.stack([v, t, p], -1),
            np.stack([q, v, p], -1),
            np.stack([p, v, t], -1),
            np.stack([p, q, v], -1),
            np.stack([t, p, v], -1),
            np.stack([v, p, q], -1),
        ],
        0,
    )
    rgb = np.take_along_axis(table, i[None, ..., None].repeat(3, -1), 0)[0]
    return np.clip(np.round(rgb * 255.0), 0, 255).astype(np.uint8)


def robot_colors(n: int, distinct: int | None = None) -> np.ndarray:
    """Distinct, saturated robot colours.

    Hues follow the golden-ratio sequence, with alternating saturation and value so that
    neighbouring indices differ strongly.

    Args:
        n: number of robots.
        distinct: if given, only this many different colours are generated and robot ``i``
            gets colour ``i % distinct`` (used by the GIF export, whose palette holds 256
            colours).

    Returns:
        uint8 array ``[n, 3]`` of RGB colours.

    >>> robot_colors(3).shape
    (3, 3)
    >>> bool((robot_colors(10, distinct=4)[4] == robot_colors(10, distinct=4)[0]).all())
    True
    """
    if n < 0:
        raise ConfigError(f"number of robots must be >= 0, got {n}")
    k = n if distinct is None else max(1, min(int(distinct), n))
    i = np.arange(k)
    hue = (i * _GOLDEN) % 1.0
    sat = np.choose(i % 3, [0.85, 0.62, 0.74])
    val = np.where(i % 2 == 0, 0.93, 0.76)
    base = hsv_to_rgb(hue, sat, val) if k else np.zeros((0, 3), np.uint8)
    return base[np.arange(n) % max(k, 1)] if n else np.zeros((0, 3), np.uint8)


def check_colors(colors: np.ndarray | None, n: int) -> np.ndarray:
    """Validate user colours (``[n, 3]`` values in 0..255) or generate :func:`robot_colors`.

    Raises:
        ConfigError: on a wrong shape or out-of-range values.
    """
    if colors is None:
        return robot_colors(n)
    arr = np.asarray(colors)
    if arr.shape != (n, 3):
        raise ConfigError(f"colors must have shape [{n}, 3] (one RGB per robot), got {arr.shape}")
    if arr.dtype != np.uint8 and (np.any(arr < 0) or np.any(arr > 255)):
        raise ConfigError("colors must be RGB values in 0..255")
    return arr.astype(np.uint8)


def fade(fill: np.ndarray, amount: float) -> np.ndarray:
    """Colours ``[n, 3]`` uint8 blended by ``amount`` (0..1) towards :data:`FREE_RGB`."""
    free = np.asarray(FREE_RGB, dtype=np.float64)
    out = fill.astype(np.float64) * (1 - amount) + free * amount
    return np.round(out).astype(np.uint8)


def finished_fill(fill: np.ndarray) -> np.ndarray:
    """Faded fill colours ``[n, 3]`` uint8 of finished robots."""
    return fade(fill, FINISHED_FADE)


def goal_color(fill: np.ndarray) -> np.ndarray:
    """Goal marker colours ``[n, 3]`` uint8 for robot fill colours."""
    return fade(fill, GOAL_FADE)


def outline_of(fill: np.ndarray) -> np.ndarray:
    """Darker outline colours ``[n, 3]`` uint8 for fill colours ``[n, 3]``."""
    return np.round(fill.astype(np.float64) * OUTLINE_SHADE).astype(np.uint8)


def to_hex(colors: np.ndarray) -> list[str]:
    """RGB uint8 ``[n, 3]`` as CSS ``#rrggbb`` strings.

    >>> to_hex(np.array([[255, 0, 16]], dtype=np.uint8))
    ['#ff0010']
    """
    return [f"#{r:02x}{g:02x}{b:02x}" for r, g, b in np.asarray(colors, dtype=np.uint8).tolist()]
