"""Fast numpy drawing of one frame: the map, goal markers and robot discs with headings.

Pixel convention: pixel column ``i`` / row ``j`` covers world ``[i, i + 1) / ppm`` by
``[j, j + 1) / ppm`` metres (``ppm`` = pixels per metre), so the image has the map's
orientation (y grows downwards, north at the top). A robot at ``(x, y)`` metres is centred
on pixel ``(floor(x * ppm), floor(y * ppm))``. Heading angle 0 points right (east), +pi/2
points down (south).

Drawing is vectorised: disc, outline, goal and heading-line pixels are precomputed offsets
that are stamped for all robots at once through flat fancy indexing.
"""

from __future__ import annotations

import math

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import colors as C
from mapf_gym.render.sampling import sample
from mapf_gym.sim.trajectory import Trajectory

#: Default scale of :func:`render_frame` / :class:`FrameRenderer`, pixels per metre.
DEFAULT_PIXELS_PER_METRE = 16.0
#: Discs are never drawn smaller than this radius, pixels (keeps robots visible when zoomed out).
MIN_RADIUS_PX = 2.5
#: Discs at least this large (pixels) get a darker outline ring.
OUTLINE_MIN_RADIUS_PX = 4.0
#: Half side of a goal marker (a hollow square), in cells.
GOAL_HALF_SIDE = 0.32


def _disc_offsets(r: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pixel offsets ``(dx, dy)`` of a disc interior and of its 1 px outline ring.

    Returns interior dx, dy and ring dx, dy (int64); the ring is empty for small discs.
    """
    big = int(math.ceil(r))
    dy, dx = np.mgrid[-big : big + 1, -big : big + 1]
    d = np.hypot(dx, dy)
    inside = d <= r + 1e-9
    if r >= OUTLINE_MIN_RADIUS_PX:
        ring = inside & (d > r - 1.0)
        fill = inside & ~ring
    else:
        ring = np.zeros_like(inside)
        fill = inside
    return dx[fill].ravel(), dy[fill].ravel(), dx[ring].ravel(), dy[ring].ravel()


def _square_ring_offsets(half: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets of a 1 px hollow square of half side ``half`` pixels."""
    dy, dx = np.mgrid[-half : half + 1, -half : half + 1]
    ring = np.maximum(np.abs(dx), np.abs(dy)) == half
    return dx[ring].ravel(), dy[ring].ravel()


def _stamp(
    flat: np.ndarray,
    width: int,
    height: int,
    cx: np.ndarray,
    cy: np.ndarray,
    dx: np.ndarray,
    dy: np.ndarray,
    values: np.ndarray,
) -> None:
    """Write ``values[k]`` at pixels ``(cx[k] + dx, cy[k] + dy)`` of a flat canvas, clipped.

    ``cx``/``cy`` may be ``[n]`` (combined with offsets ``dx``/``dy`` ``[m]``) or already
    ``[n, m]`` (then ``dx``/``dy`` are zero scalars). ``values`` is ``[n]`` or ``[n, 3]``.
    """
    xs = cx[:, None] + dx[None, :] if cx.ndim == 1 else cx
    ys = cy[:, None] + dy[None, :] if cy.ndim == 1 else cy
    ok = (xs >= 0) & (xs < width) & (ys >= 0) & (ys < height)
    vals = np.broadcast_to(values[:, None], xs.shape + values.shape[1:])
    flat[(ys * width + xs)[ok]] = vals[ok]


class FrameRenderer:
    """Renders frames of one map at a fixed scale, caching the background and disc stamps.

    Build it once and call :meth:`render` every step (a 1000-robot frame of the warehouse map
    takes a few milliseconds, mostly the copy of the cached background).

    Args:
        grid: the map.
        radius: robot disc radius, metres.
        goals: int array ``[robots, 2]`` of goal cells ``(x, y)``, drawn as hollow squares in
            each robot's colour; or ``None``.
        pixels_per_metre: scale, pixels per metre.
        colors: uint8 array ``[robots, 3]`` of robot colours, or ``None`` for
            :func:`~mapf_gym.render.colors.robot_colors`.

    Raises:
        ConfigError: on a non-positive radius or scale, goals outside the map, or colours
            whose count differs from the goals'.

    >>> import numpy as np
    >>> from mapf_gym.maps.grid import GridMap
    >>> r = FrameRenderer(GridMap(np.ones((4, 6), bool)), 0.3, pixels_per_metre=10)
    >>> r.render(np.array([[1.5, 2.5]]), np.array([0.0])).shape
    (40, 60, 3)
    """

    def __init__(
        self,
        grid: GridMap,
        radius: float,
        *,
        goals: np.ndarray | None = None,
        pixels_per_metre: float = DEFAULT_PIXELS_PER_METRE,
        colors: np.ndarray | None = None,
    ) -> None:
        if not (math.isfinite(radius) and radius > 0):
            raise ConfigError(f"radius must be a positive number of metres, got {radius}")
        if not (math.isfinite(pixels_per_metre) and pixels_per_metre > 0):
            raise ConfigError(f"pixels_per_metre must be positive, got {pixels_per_metre}")
        self.grid = grid
        self.radius = float(radius)
        self.pixels_per_metre = float(pixels_per_metre)
        cell_px = grid.cell_size * self.pixels_per_metre
        self.width = max(1, int(round(grid.width * cell_px)))
        self.height = max(1, int(round(grid.height * cell_px)))
        self.radius_px = max(self.radius * self.pixels_per_metre, MIN_RADIUS_PX)
        self._fill_dx, self._fill_dy, self._ring_dx, self._ring_dy = _disc_offsets(self.radius_px)
        # Heading line samples from the centre to the rim, every half pixel.
        self._head_t = np.arange(0.5, self.radius_px, 0.5)
        self.goals = None if goals is None else self._check_goals(goals)
        self._fixed_n: int | None = None
        if self.goals is not None:
            self._fixed_n = len(self.goals)
        if colors is not None:
            n = len(np.asarray(colors)) if self._fixed_n is None else self._fixed_n
            self._fixed_n = n
        self._user_colors = None if colors is None else C.check_colors(colors, self._fixed_n)
        self._styles: dict[int, dict[str, np.ndarray]] = {}
        self._backgrounds: dict[int, np.ndarray] = {}
        self._map_free, self._map_lines = self._map_masks()

    @property
    def shape(self) -> tuple[int, int, int]:
        """Shape ``(height, width, 3)`` of the rendered frames, pixels."""
        return self.height, self.width, 3

    def _check_goals(self, goals: np.ndarray) -> np.ndarray:
        g = np.asarray(goals)
        if g.ndim != 2 or g.shape[1] != 2:
            raise ConfigError(f"goals must have shape [robots, 2], got {g.shape}")
        g = g.astype(np.int64)
        bad = (g[:, 0] < 0) | (g[:, 0] >= self.grid.width) | (g[:, 1] < 0)
        bad |= g[:, 1] >= self.grid.height
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ConfigError(f"goal of robot {i} {tuple(g[i].tolist())} is outside the map")
        return g

    def _map_masks(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-pixel passable mask ``[H, W]`` and cell-border mask (grid lines)."""
        cell_px = self.grid.cell_size * self.pixels_per_metre
        col = np.minimum(
            ((np.arange(self.width) + 0.5) / cell_px).astype(np.int64), self.grid.width - 1
        )
        row = np.minimum(
            ((np.arange(self.height) + 0.5) / cell_px).astype(np.int64), self.grid.height - 1
        )
        free = self.grid.free[row[:, None], col[None, :]]
        if cell_px < 6:
            return free, np.zeros_like(free)
        first_col = np.r_[True, col[1:] != col[:-1]]
        first_row = np.r_[True, row[1:] != row[:-1]]
        return free, free & (first_col[None, :] | first_row[:, None])

    def style(self, n: int) -> dict[str, np.ndarray]:
        """Colour tables (uint8 ``[n, 3]`` each) for ``n`` robots: fill, outline, fin_fill, ..."""
        if self._fixed_n is not None and n != self._fixed_n:
            raise ConfigError(
                f"this renderer was built for {self._fixed_n} robots (from its "
                f"goals or colors), got poses of {n} robots"
            )
        if n not in self._styles:
            fill = self._user_colors if self._user_colors is not None else C.robot_colors(n)
            fin = C.finished_fill(fill)
            self._styles[n] = {
                "fill": fill,
                "outline": C.outline_of(fill),
                "fin_fill": fin,
                "fin_outline": C.outline_of(fin),
                "goal": C.goal_color(fill),
                "heading": np.tile(np.array(C.HEADING_RGB, np.uint8), (n, 1)),
                "fin_heading": np.tile(np.array(C.FINISHED_HEADING_RGB, np.uint8), (n, 1)),
            }
        return self._styles[n]

    def compose_background(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """Map and goal markers on a canvas of per-pixel ``values`` (RGB triples or indices).

        Args:
            values: ``free``, ``grid``, ``blocked`` (shape ``()`` or ``(3,)``) and ``goal``
                (``[robots]`` or ``[robots, 3]``, the goal marker colours).
        """
        vshape = np.shape(values["free"])
        canvas = np.empty((self.height, self.width) + vshape, dtype=np.uint8)
        canvas[...] = values["blocked"]
        canvas[self._map_free] = values["free"]
        canvas[self._map_lines] = values["grid"]
        if self.goals is not None and len(self.goals):
            half = max(2, int(round(GOAL_HALF_SIDE * self.grid.cell_size * self.pixels_per_metre)))
            dx, dy = _square_ring_offsets(half)
            centre = (self.goals + 0.5) * self.grid.cell_size * self.pixels_per_metre
            cx, cy = np.floor(centre).astype(np.int64).T
            flat = canvas.reshape((-1,) + vshape)
            _stamp(flat, self.width, self.height, cx, cy, dx, dy, values["goal"])
        return canvas

    def _background(self, n: int) -> np.ndarray:
        if self.goals is None:
            n = -1  # the background does not depend on the number of robots
        if n not in self._backgrounds:
            rgb = {
                k: np.array(v, np.uint8)
                for k, v in (("free", C.FREE_RGB), ("grid", C.GRID_RGB), ("blocked", C.BLOCKED_RGB))
            }
            rgb["goal"] = self.style(n)["goal"] if self.goals is not None else np.zeros((0, 3))
            self._backgrounds[n] = self.compose_background(rgb)
        return self._backgrounds[n]

    def check_poses(
        self, positions: np.ndarray, angles: np.ndarray, finished: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Validate and convert poses; returns float positions ``[n, 2]``, angles, finished.

        Raises:
            ConfigError: on wrong shapes or a non-finite pose (naming the robot).
        """
        p = np.asarray(positions, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ConfigError(f"positions must have shape [robots, 2], got {p.shape}")
        a = np.asarray(angles, dtype=np.float64)
        if a.shape != (len(p),):
            raise ConfigError(f"angles must have shape [{len(p)}], got {a.shape}")
        bad = ~(np.isfinite(p).all(axis=1) & np.isfinite(a))
        if bad.any():
            raise ConfigError(f"robot {int(np.flatnonzero(bad)[0])} has a non-finite pose")
        if finished is None:
            f = np.zeros(len(p), dtype=bool)
        else:
            f = np.asarray(finished, dtype=bool)
            if f.shape != (len(p),):
                raise ConfigError(f"finished must have shape [{len(p)}], got {f.shape}")
        return p, a, f

    def paint(
        self,
        canvas: np.ndarray,
        positions: np.ndarray,
        angles: np.ndarray,
        finished: np.ndarray,
        style: dict[str, np.ndarray],
    ) -> None:
        """Draw robots onto ``canvas`` (``[H, W, 3]`` RGB or ``[H, W]`` indices) in place.

        ``style`` holds per-robot values (``fill``, ``outline``, ``fin_fill``,
        ``fin_outline``, ``heading``, ``fin_heading``) of the canvas' value type. Poses must
        already be checked (see :meth:`check_poses`).
        """
        if not len(positions):
            return
        w, h = self.width, self.height
        flat = canvas.reshape((w * h,) + canvas.shape[2:])
        px = positions * self.pixels_per_metre
        cx, cy = np.floor(px).astype(np.int64).T
        fin = finished.reshape((-1,) + (1,) * (style["fill"].ndim - 1))
        _stamp(
            flat,
            w,
            h,
            cx,
            cy,
            self._fill_dx,
            self._fill_dy,
            np.where(fin, style["fin_fill"], style["fill"]),
        )
        if len(self._ring_dx):
            _stamp(
                flat,
                w,
                h,
                cx,
                cy,
                self._ring_dx,
                self._ring_dy,
                np.where(fin, style["fin_outline"], style["outline"]),
            )
        t = self._head_t[None, :]
        # Offsets from the centre pixel, rounded, so the line starts in the centre pixel.
        hx = cx[:, None] + np.rint(t * np.cos(angles)[:, None]).astype(np.int64)
        hy = cy[:, None] + np.rint(t * np.sin(angles)[:, None]).astype(np.int64)
        _stamp(
            flat,
            w,
            h,
            hx,
            hy,
            np.int64(0),
            np.int64(0),
            np.where(fin, style["fin_heading"], style["heading"]),
        )

    def render(
        self, positions: np.ndarray, angles: np.ndarray, finished: np.ndarray | None = None
    ) -> np.ndarray:
        """Render one frame.

        Args:
            positions: ``[robots, 2]`` disc centres, metres.
            angles: ``[robots]`` headings, radians (0 = east, pi/2 = south).
            finished: ``[robots]`` bool, finished robots are drawn faded; ``None`` = none.

        Returns:
            uint8 array ``[H, W, 3]`` (a new array every call).
        """
        p, a, f = self.check_poses(positions, angles, finished)
        out = self._background(len(p)).copy()
        self.paint(out, p, a, f, self.style(len(p)))
        return out

    def render_at(self, trajectory: Trajectory, time: float) -> np.ndarray:
        """Render a recorded run at simulated ``time`` seconds (poses interpolated).

        Raises:
            ConfigError: on an empty trajectory or non-finite poses.
        """
        p, a, f = sample(trajectory, np.array([time], dtype=np.float64))
        return self.render(p[0], a[0], f[0])


def render_frame(
    grid: GridMap,
    positions: np.ndarray,
    angles: np.ndarray,
    radius: float,
    *,
    goals: np.ndarray | None = None,
    finished: np.ndarray | None = None,
    pixels_per_metre: float = DEFAULT_PIXELS_PER_METRE,
    colors: np.ndarray | None = None,
) -> np.ndarray:
    """Render one frame of robots on a map (builds a throw-away :class:`FrameRenderer`).

    Args:
        grid: the map.
        positions: ``[robots, 2]`` disc centres, metres.
        angles: ``[robots]`` headings, radians (0 = east, pi/2 = south).
        radius: disc radius, metres.
        goals: ``[robots, 2]`` goal cells drawn as hollow squares, or ``None``.
        finished: ``[robots]`` bool, finished robots are drawn faded, or ``None``.
        pixels_per_metre: scale, pixels per metre.
        colors: ``[robots, 3]`` uint8 robot colours, or ``None`` for the default palette.

    Returns:
        uint8 array ``[H, W, 3]`` with ``H = round(height * ppm)``, ``W = round(width * ppm)``.

    >>> import numpy as np
    >>> from mapf_gym.maps.grid import GridMap
    >>> img = render_frame(GridMap(np.ones((2, 3), bool)), np.array([[0.5, 0.5]]),
    ...                    np.array([0.0]), 0.3, pixels_per_metre=20)
    >>> img.shape, img.dtype.name
    ((40, 60, 3), 'uint8')
    """
    renderer = FrameRenderer(
        grid, radius, goals=goals, pixels_per_metre=pixels_per_metre, colors=colors
    )
    return renderer.render(positions, angles, finished)
