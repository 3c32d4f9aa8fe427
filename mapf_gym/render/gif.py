"""Export a whole run as an animated GIF (Pillow).

Frames are drawn directly as palette indices by :class:`~mapf_gym.render.frames.FrameRenderer`
with one exact shared palette (no colour quantisation), so export is fast and colours do not
flicker. A GIF palette holds 256 colours, so robot colours repeat every
:data:`GIF_DISTINCT_COLORS` robots.
"""

from __future__ import annotations

import math
import os
import warnings
from pathlib import Path

import numpy as np
from PIL import Image

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import colors as C
from mapf_gym.render.frames import FrameRenderer
from mapf_gym.render.sampling import frame_times, sample
from mapf_gym.sim.trajectory import Trajectory

#: Number of different robot colours in a GIF (5 shades each + 5 map colours <= 256).
GIF_DISTINCT_COLORS = 50
#: Longer image side targeted by the automatic GIF scale, pixels.
GIF_TARGET_SIDE_PX = 1280
#: The last frame is held this much longer before the animation loops, milliseconds.
GIF_HOLD_LAST_MS = 1000

_STYLE_KEYS = ("fill", "outline", "fin_fill", "fin_outline", "goal", "heading", "fin_heading")


def auto_pixels_per_metre(grid: GridMap, target_side_px: int = GIF_TARGET_SIDE_PX) -> float:
    """A scale that makes the longer image side about ``target_side_px`` (4..32 px per metre).

    >>> import numpy as np
    >>> auto_pixels_per_metre(GridMap(np.ones((63, 161), bool)))
    7.950310559006211
    """
    side_m = max(grid.width, grid.height) * grid.cell_size
    return float(np.clip(target_side_px / side_m, 4.0, 32.0))


def indexed_style(
    renderer: FrameRenderer, n: int
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Exact palette drawing tables for ``n`` robots.

    Returns:
        palette uint8 ``[P, 3]`` (``P <= 256``), the background as palette indices
        ``[H, W]`` uint8, and per-robot index tables (same keys as ``renderer.style(n)``).

    Raises:
        ConfigError: if the renderer's colours need more than 256 palette entries.
    """
    style = renderer.style(n)
    base = np.array([C.FREE_RGB, C.GRID_RGB, C.BLOCKED_RGB], dtype=np.uint8)
    every = np.concatenate([base] + [style[k] for k in _STYLE_KEYS])
    palette, inverse = np.unique(every, axis=0, return_inverse=True)
    if len(palette) > 256:
        raise ConfigError(
            f"a GIF palette holds 256 colours, these robots need {len(palette)}; "
            f"use at most {GIF_DISTINCT_COLORS} distinct robot colours"
        )
    inverse = inverse.reshape(-1).astype(np.uint8)
    tables = {k: inverse[3 + i * n : 3 + (i + 1) * n] for i, k in enumerate(_STYLE_KEYS)}
    values = {"free": inverse[0], "grid": inverse[1], "blocked": inverse[2], "goal": tables["goal"]}
    return palette, renderer.compose_background(values), tables


def _plan_frames(
    traj: Trajectory, fps: float, speedup: float, max_frames: int
) -> tuple[np.ndarray, float]:
    """Frame times (seconds of simulated time) and the speed-up actually used."""
    if not (math.isfinite(fps) and fps > 0):
        raise ConfigError(f"fps must be positive, got {fps}")
    if not (math.isfinite(speedup) and speedup > 0):
        raise ConfigError(f"speedup must be positive, got {speedup}")
    if max_frames < 2:
        raise ConfigError(f"max_frames must be at least 2, got {max_frames}")
    if len(traj) == 0:
        raise ConfigError("cannot export an empty trajectory (no samples)")
    start, end = float(traj.times[0]), float(traj.times[-1])
    times = frame_times(start, end, speedup / fps)
    if len(times) > max_frames:
        needed = (end - start) * fps / (max_frames - 1) * (1 + 1e-9)
        warnings.warn(
            f"{len(times)} GIF frames at speedup {speedup:g} exceed max_frames="
            f"{max_frames}; using speedup {needed:.3g} to show the whole run",
            stacklevel=3,
        )
        speedup = needed
        times = frame_times(start, end, speedup / fps)
    return times, speedup


def save_gif(
    trajectory: Trajectory,
    grid: GridMap,
    path: str | os.PathLike[str],
    *,
    fps: float = 10.0,
    speedup: float = 1.0,
    pixels_per_metre: float | None = None,
    max_frames: int = 500,
    colors: np.ndarray | None = None,
) -> Path:
    """Write a whole run as a looping animated GIF.

    Frame ``k`` shows the robots at simulated time ``t0 + k * speedup / fps`` (and the last
    frame at the end of the run), so the GIF plays ``speedup`` times faster than real time.
    Identical consecutive frames are merged by Pillow (their durations add up).

    Args:
        trajectory: the run to export (goals and finished flags are drawn when present).
        grid: the map.
        path: output file.
        fps: GIF frames per second of playback.
        speedup: simulated seconds per second of playback.
        pixels_per_metre: scale; ``None`` fits the longer side to about 1280 px.
        max_frames: upper bound on frames (a GIF keeps every frame in memory while encoding);
            a longer run raises the speed-up (with a warning) instead of dropping its end.
        colors: ``[robots, 3]`` uint8 robot colours (at most 50 distinct), or ``None``.

    Returns:
        The path written.

    Raises:
        ConfigError: on non-positive fps/speedup/scale, an empty trajectory, a non-finite
            pose, too many distinct colours, or a file that cannot be written (an
            ``OSError``: missing folder, a directory, no permission; the message names it).
    """
    times, _ = _plan_frames(trajectory, fps, speedup, int(max_frames))
    n = trajectory.num_robots
    ppm = auto_pixels_per_metre(grid) if pixels_per_metre is None else pixels_per_metre
    if colors is None:
        colors = C.robot_colors(n, distinct=GIF_DISTINCT_COLORS)
    renderer = FrameRenderer(
        grid,
        trajectory.radius,
        goals=trajectory.goals,
        pixels_per_metre=ppm,
        colors=colors if n else None,
    )
    palette, background, tables = indexed_style(renderer, n)
    flat_palette = palette.reshape(-1).tolist()
    positions, angles, finished = sample(trajectory, times)
    frames = []
    for k in range(len(times)):
        canvas = background.copy()
        renderer.paint(
            canvas,
            positions[k].astype(np.float64),
            angles[k].astype(np.float64),
            finished[k],
            tables,
        )
        img = Image.frombytes("P", (renderer.width, renderer.height), canvas.tobytes())
        img.putpalette(flat_palette)
        frames.append(img)
    frame_ms = 1000.0 / fps
    durations = [frame_ms] * len(frames)
    durations[-1] += GIF_HOLD_LAST_MS
    out = Path(path)
    try:
        frames[0].save(
            out,
            format="GIF",
            save_all=True,
            append_images=frames[1:],
            duration=durations,
            loop=0,
            optimize=True,
        )
    except OSError as exc:
        raise ConfigError(f"cannot write GIF {out}: {exc.strerror or exc}") from exc
    return out
