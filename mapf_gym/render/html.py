"""Export a whole run as one self-contained HTML replay (no network, no external script).

The page draws the map and robots on a ``<canvas>`` and has play/pause, a time slider, a
speed selector and a time display (see :mod:`mapf_gym.render.html_template`). The run is
sampled at ``fps`` frames per simulated second and embedded compactly: positions as int16
multiples of :func:`position_quantum` (1 cm on maps up to 327 m), headings as uint8
(1/256 turn), finished flags as uint8, each delta-coded along time per robot and
zlib-deflated (decoded by the browser's ``DecompressionStream``), then base64 in a JSON
block.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import colors as C
from mapf_gym.render.html_template import PAGE
from mapf_gym.render.sampling import frame_times, sample
from mapf_gym.sim.trajectory import Trajectory

#: Format version of the embedded replay data.
REPLAY_FORMAT_VERSION = 1
_INT16_MAX = 32767


def position_quantum(extent_m: float) -> float:
    """Metres per int16 step: 1 cm, or coarser (whole mm) when ``extent_m`` exceeds 327 m.

    >>> position_quantum(161.0)
    0.01
    >>> position_quantum(1000.0)
    0.031
    """
    q = 0.01
    if extent_m / q > _INT16_MAX - 1:
        q = math.ceil(extent_m / (_INT16_MAX - 1) * 1000.0) / 1000.0
    return q


def _pack(arr: np.ndarray, compress: bool) -> str:
    data = np.ascontiguousarray(arr).tobytes()
    if compress:
        data = zlib.compress(data, 6)
    return base64.b64encode(data).decode("ascii")


def _delta(arr: np.ndarray) -> np.ndarray:
    """Differences along the last axis, first value kept (wrapping integer arithmetic)."""
    out = arr.copy()
    out[..., 1:] = arr[..., 1:] - arr[..., :-1]
    return out


def encode_replay(
    trajectory: Trajectory, grid: GridMap, *, fps: float, compress: bool = True
) -> dict[str, Any]:
    """The replay data embedded in the page, as a JSON-serialisable dict.

    Args:
        trajectory: the run.
        grid: the map.
        fps: stored frames per simulated second.
        compress: zlib-deflate the binary blobs.

    Raises:
        ConfigError: on a non-positive fps, an empty trajectory, non-finite poses, or robots
            further than 327 * quantum metres from the origin.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise ConfigError(f"fps must be positive, got {fps}")
    if len(trajectory) == 0:
        raise ConfigError("cannot export an empty trajectory (no samples)")
    times = frame_times(float(trajectory.times[0]), float(trajectory.times[-1]), 1.0 / fps)
    positions, angles, finished = sample(trajectory, times)
    n = trajectory.num_robots
    extent = max(grid.width, grid.height) * grid.cell_size + 2.0  # margin for robots at edges
    q = position_quantum(extent)
    cells = np.round(positions / q)
    if n and np.abs(cells).max() > _INT16_MAX:
        k, i = np.argwhere(np.abs(cells).max(axis=2) > _INT16_MAX)[0]
        raise ConfigError(f"robot {i} at t={times[k]:.3f} s is too far outside the map to encode")
    pos = cells.astype("<i2").transpose(1, 2, 0)  # [robots, 2, frames]
    turns = np.round(angles.astype(np.float64) / (2 * np.pi) * 256.0).astype(np.int64) % 256
    ang = turns.astype(np.uint8).T  # [robots, frames]
    fill = C.robot_colors(n)
    fin_fill = C.finished_fill(fill)
    data: dict[str, Any] = {
        "version": REPLAY_FORMAT_VERSION,
        "compressed": bool(compress),
        "width": grid.width,
        "height": grid.height,
        "cellSize": grid.cell_size,
        "name": grid.name,
        "radius": float(trajectory.radius),
        "fps": float(fps),
        "frames": len(times),
        "robots": n,
        "quantum": q,
        "times": _pack(times.astype("<f4"), False),
        "free": _pack(grid.free.astype(np.uint8), compress),
        "pos": _pack(_delta(pos), compress),
        "ang": _pack(_delta(ang), compress),
        "fin": None
        if trajectory.finished is None
        else _pack(_delta(finished.astype(np.uint8).T), compress),
        "goals": None
        if trajectory.goals is None
        else np.asarray(trajectory.goals, dtype=np.int64).reshape(-1).tolist(),
        "colors": C.to_hex(fill),
        "outlines": C.to_hex(C.outline_of(fill)),
        "finColors": C.to_hex(fin_fill),
        "goalColors": C.to_hex(C.goal_color(fill)),
        "finOutlines": C.to_hex(C.outline_of(fin_fill)),
        "style": {
            k: C.to_hex(np.array([v], np.uint8))[0]
            for k, v in (
                ("free", C.FREE_RGB),
                ("grid", C.GRID_RGB),
                ("blocked", C.BLOCKED_RGB),
                ("heading", C.HEADING_RGB),
                ("finHeading", C.FINISHED_HEADING_RGB),
            )
        },
    }
    return data


def decode_replay(data: dict[str, Any]) -> dict[str, np.ndarray]:
    """Invert :func:`encode_replay` (the same decoding the page's script does).

    Returns:
        ``times`` ``[F]`` s, ``positions`` ``[F, robots, 2]`` m, ``angles`` ``[F, robots]``
        rad in ``[0, 2 pi)``, ``finished`` ``[F, robots]`` bool (or absent), ``free`` map.
    """

    def blob(s: str, compressed: bool) -> bytes:
        raw = base64.b64decode(s)
        return zlib.decompress(raw) if compressed else raw

    z, f, n = data["compressed"], data["frames"], data["robots"]
    out: dict[str, np.ndarray] = {
        "times": np.frombuffer(blob(data["times"], False), "<f4").astype(np.float64)
    }
    pos = np.frombuffer(blob(data["pos"], z), "<i2").reshape(n, 2, f)
    pos = np.cumsum(pos, axis=-1, dtype=np.int16)  # wraps like the JS Int16Array
    out["positions"] = pos.transpose(2, 0, 1).astype(np.float64) * data["quantum"]
    ang = np.cumsum(np.frombuffer(blob(data["ang"], z), np.uint8).reshape(n, f), -1, dtype=np.uint8)
    out["angles"] = ang.T.astype(np.float64) * (2 * np.pi / 256)
    if data["fin"] is not None:
        fin = np.cumsum(
            np.frombuffer(blob(data["fin"], z), np.uint8).reshape(n, f), -1, dtype=np.uint8
        )
        out["finished"] = fin.T.astype(bool)
    free = np.frombuffer(blob(data["free"], z), np.uint8)
    out["free"] = free.reshape(data["height"], data["width"]).astype(bool)
    return out


def build_page(data: dict[str, Any], title: str) -> str:
    """The complete HTML text for encoded replay ``data``."""
    payload = json.dumps(data, separators=(",", ":")).replace("<", "\\u003c")
    return PAGE.replace("__TITLE__", html.escape(title)).replace("__DATA__", payload)


def save_html(
    trajectory: Trajectory,
    grid: GridMap,
    path: str | os.PathLike[str],
    *,
    title: str = "mapf-gym replay",
    fps: float = 10.0,
    autoplay: bool = True,
    compress: bool = True,
) -> Path:
    """Write a run as one self-contained HTML file that any modern browser replays offline.

    The page shows the map, the robots (discs with a heading line, one colour each, faded
    once finished), goal markers, play/pause (space), a time slider (arrow keys step), a
    speed selector, the current time and the robot under the mouse.

    Args:
        trajectory: the run (goals and finished flags are shown when present).
        grid: the map.
        path: output file.
        title: page title.
        fps: stored frames per simulated second (file size grows linearly with it).
        autoplay: start playing when opened (``#paused`` in the URL overrides).
        compress: deflate the data (needs ``DecompressionStream``: Chromium 80+, Firefox 113+,
            Safari 16.4+); ``False`` works in older browsers but the file is larger.

    Returns:
        The path written.

    Raises:
        ConfigError: see :func:`encode_replay`; also if the file cannot be written (an
            ``OSError``: missing folder, a directory, no permission; the message names it).
    """
    data = encode_replay(trajectory, grid, fps=fps, compress=compress)
    data["autoplay"] = bool(autoplay)
    data["title"] = title
    out = Path(path)
    try:
        out.write_text(build_page(data, title), encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot write HTML {out}: {exc.strerror or exc}") from exc
    return out
