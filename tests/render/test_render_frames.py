import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import FrameRenderer, render_frame, robot_colors
from mapf_gym.render import colors as C
from mapf_gym.render.frames import MIN_RADIUS_PX

RED = np.array([[200, 30, 30]], dtype=np.uint8)


def empty(w=5, h=5):
    return GridMap(np.ones((h, w), dtype=bool))


def one_robot(angle, finished=None, ppm=20.0):
    """A 0.4 m robot at (2.5, 2.5) m on a 5x5 map at 20 px/m: centre pixel (50, 50), r = 8 px."""
    return render_frame(
        empty(),
        np.array([[2.5, 2.5]]),
        np.array([angle]),
        0.4,
        finished=finished,
        pixels_per_metre=ppm,
        colors=RED,
    )


def test_shape_and_dtype():
    img = render_frame(
        GridMap(np.ones((4, 6), bool)), np.zeros((0, 2)), np.zeros(0), 0.2, pixels_per_metre=10
    )
    assert img.shape == (40, 60, 3)
    assert img.dtype == np.uint8
    r = FrameRenderer(GridMap(np.ones((4, 6), bool)), 0.2, pixels_per_metre=7.5)
    assert r.render(np.array([[1.0, 1.0]]), np.array([0.0])).shape == r.shape == (30, 45, 3)


def test_robot_pixels_and_heading_east():
    img = one_robot(0.0)
    heading = np.array(C.HEADING_RGB)
    # Heading line runs from the centre to the rim towards +x (east).
    for k in range(1, 7):
        assert (img[50, 50 + k] == heading).all(), k
    # West, north and south of the centre (inside the disc) is the fill colour.
    for y, x in ((50, 45), (45, 50), (55, 50)):
        assert (img[y, x] == RED[0]).all(), (y, x)
    # Outline ring at the rim, background outside the disc.
    assert (img[50, 42] == C.outline_of(RED)[0]).all()
    assert (img[50, 62] == np.array(C.FREE_RGB)).all()
    assert (img[30, 30] == np.array(C.FREE_RGB)).all()


def test_heading_south_points_down():
    img = one_robot(np.pi / 2)
    heading = np.array(C.HEADING_RGB)
    for k in range(1, 7):
        assert (img[50 + k, 50] == heading).all(), k
        assert (img[50 - k, 50] == RED[0]).all(), k
    assert (img[50, 55] == RED[0]).all()
    east = one_robot(0.0)
    assert not np.array_equal(img, east)


def test_blocked_cells_drawn_dark():
    grid = GridMap.from_ascii("""
    .@.
    ...
    """)
    img = render_frame(grid, np.zeros((0, 2)), np.zeros(0), 0.2, pixels_per_metre=10)
    assert (img[5, 15] == np.array(C.BLOCKED_RGB)).all()
    assert img[0:10, 10:20].mean() < 80
    assert img[10:20, 10:20].mean() > 200
    assert (img[5, 5] == np.array(C.FREE_RGB)).all()


def test_finished_robot_drawn_differently():
    normal = one_robot(0.0, finished=np.array([False]))
    done = one_robot(0.0, finished=np.array([True]))
    assert (done[50, 45] == C.finished_fill(RED)[0]).all()
    assert done[50, 45].astype(int).sum() > normal[50, 45].astype(int).sum()  # faded
    assert (done[50, 53] == np.array(C.FINISHED_HEADING_RGB)).all()
    assert np.array_equal(normal, one_robot(0.0))  # finished=None means not finished


def test_goals_drawn_as_squares_in_robot_colour():
    grid = empty()
    img = render_frame(
        grid,
        np.array([[0.5, 0.5]]),
        np.array([0.0]),
        0.2,
        goals=np.array([[3, 1]]),
        pixels_per_metre=20,
        colors=RED,
    )
    half = int(round(0.32 * 20))
    goal = C.goal_color(RED)[0]
    assert (img[30 - half, 70] == goal).all() and (img[30, 70 + half] == goal).all()
    assert (img[30, 70] == np.array(C.FREE_RGB)).all()  # hollow


def test_frame_renderer_equals_render_frame():
    rng = np.random.default_rng(7)
    grid = GridMap(rng.random((12, 20)) > 0.2)
    n = 40
    pos = rng.uniform(-0.3, 20.3, (n, 2)) * [1, 12 / 20]
    ang = rng.uniform(-4, 4, n)
    fin = rng.random(n) < 0.4
    goals = grid.free_cells()[rng.choice(grid.num_free, n, replace=False)]
    ref = render_frame(grid, pos, ang, 0.3, goals=goals, finished=fin, pixels_per_metre=13)
    r = FrameRenderer(grid, 0.3, goals=goals, pixels_per_metre=13)
    assert np.array_equal(r.render(pos, ang, fin), ref)
    assert np.array_equal(r.render(pos, ang, fin), ref)  # the cached background is not mutated
    other = r.render(pos + 1.0, ang, fin)
    assert not np.array_equal(other, ref)


def test_robots_partly_outside_are_clipped():
    img = render_frame(
        empty(3, 3),
        np.array([[-0.1, 0.5], [3.05, 2.9]]),
        np.array([np.pi, 2.0]),
        0.3,
        pixels_per_metre=10,
    )
    assert img.shape == (30, 30, 3)
    cols = robot_colors(2)
    assert (img[5, 1] == cols[0]).all()


def test_small_scale_keeps_robots_visible():
    img = render_frame(
        empty(), np.array([[2.5, 2.5]]), np.array([0.0]), 0.05, pixels_per_metre=4, colors=RED
    )
    assert (img == RED[0]).all(axis=2).sum() >= 3
    assert MIN_RADIUS_PX >= 2


def test_bad_input_raises():
    r = FrameRenderer(empty(), 0.2, goals=np.array([[0, 0], [1, 1]]))
    with pytest.raises(ConfigError, match="2 robots"):
        r.render(np.zeros((3, 2)), np.zeros(3))
    with pytest.raises(ConfigError, match="robot 1"):
        r.render(np.array([[1.0, 1.0], [np.nan, 1.0]]), np.zeros(2))
    with pytest.raises(ConfigError, match="angles"):
        r.render(np.zeros((2, 2)), np.zeros(3))
    with pytest.raises(ConfigError, match="positions"):
        r.render(np.zeros((2, 3)), np.zeros(2))
    with pytest.raises(ConfigError, match="outside the map"):
        FrameRenderer(empty(), 0.2, goals=np.array([[5, 0]]))
    with pytest.raises(ConfigError):
        FrameRenderer(empty(), -1.0)
    with pytest.raises(ConfigError):
        FrameRenderer(empty(), 0.2, pixels_per_metre=0)
    with pytest.raises(ConfigError, match="colors"):
        render_frame(empty(), np.zeros((2, 2)), np.zeros(2), 0.2, colors=RED)


def test_robot_colors_distinct_and_saturated():
    cols = robot_colors(60).astype(int)
    assert len(np.unique(cols, axis=0)) == 60
    assert (cols.max(axis=1) - cols.min(axis=1)).min() > 60
    assert np.array_equal(robot_colors(1000)[:60], robot_colors(60))
