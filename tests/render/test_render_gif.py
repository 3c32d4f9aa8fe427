import numpy as np
import pytest
from PIL import Image

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import FrameRenderer, save_gif
from mapf_gym.render import colors as C
from mapf_gym.render.gif import GIF_DISTINCT_COLORS, indexed_style
from mapf_gym.render.sampling import frame_times, sample
from mapf_gym.sim.trajectory import Trajectory

GRID = GridMap.from_ascii("""
........
..@@....
........
....@...
........
""")


def moving_run(duration=4.0, samples=21, finished=True):
    """Robot 0 drives east along row 0, robot 1 south along column 7, robot 2 waits."""
    t = np.linspace(0.0, duration, samples)
    pos = np.zeros((samples, 3, 2))
    ang = np.zeros((samples, 3))
    pos[:, 0] = np.stack([0.5 + t * 6.5 / duration, np.full(samples, 0.5)], 1)
    pos[:, 1] = np.stack([np.full(samples, 7.5), 0.5 + t * 4.0 / duration], 1)
    ang[:, 1] = np.pi / 2
    pos[:, 2] = [3.5, 4.5]
    ang[:, 2] = np.pi
    fin = None
    if finished:
        fin = np.zeros((samples, 3), bool)
        fin[samples // 2 :, 2] = True
    return Trajectory(t, pos, ang, 0.3, np.array([[7, 0], [7, 4], [3, 4]]), fin)


def test_frame_times_end_exactly():
    assert frame_times(0.0, 1.0, 0.25).tolist() == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert frame_times(0.0, 1.05, 0.5).tolist() == [0.0, 0.5, 1.0, 1.05]
    with pytest.raises(ConfigError):
        frame_times(0.0, 1.0, 0.0)


def test_sample_interpolates_positions_angles_and_flags():
    t = np.array([0.0, 1.0, 2.0])
    pos = np.array([[[0.0, 0.0]], [[1.0, 2.0]], [[1.0, 2.0]]])
    ang = np.array([[3.0], [-3.0], [-3.0]])  # shortest way crosses pi
    fin = np.array([[False], [True], [True]])
    p, a, f = sample(Trajectory(t, pos, ang, 0.2, None, fin), np.array([0.5, 1.0, 5.0]))
    assert np.allclose(p[:, 0], [[0.5, 1.0], [1.0, 2.0], [1.0, 2.0]])
    assert abs(np.angle(np.exp(1j * (a[0, 0] - np.pi)))) < 1e-5
    assert f[:, 0].tolist() == [False, True, True]
    bad = Trajectory(t, pos * np.array([1, np.nan])[None, None], ang)
    with pytest.raises(ConfigError, match="robot 0"):
        sample(bad, t)


def test_gif_frames_size_and_pixels(tmp_path):
    run = moving_run()
    out = save_gif(run, GRID, tmp_path / "run.gif", fps=10, speedup=2.0, pixels_per_metre=20)
    assert out.exists()
    expected = len(frame_times(0.0, 4.0, 0.2))
    with Image.open(out) as im:
        assert im.n_frames == expected == 21
        assert im.size == (160, 100)
        assert im.info["duration"] == 100
        im.seek(10)  # t = 2 s: robot 0 at x = 3.75 m, robot 2 finished
        rgb = np.asarray(im.convert("RGB"))
    cols = C.robot_colors(3, distinct=GIF_DISTINCT_COLORS)
    assert (rgb[10, int(3.75 * 20) - 3] == cols[0]).all()  # west of centre: fill
    assert (rgb[10, int(3.75 * 20) + 3] == np.array(C.HEADING_RGB)).all()  # east: heading
    assert (rgb[int(2.5 * 20) + 3, 150] == np.array(C.HEADING_RGB)).all()  # robot 1 south
    assert (rgb[90, 70 + 3] == C.finished_fill(cols[2:3])[0]).all()


def test_gif_frame_matches_frame_renderer(tmp_path):
    run = moving_run()
    out = save_gif(run, GRID, tmp_path / "run.gif", fps=5, pixels_per_metre=12)
    cols = C.robot_colors(3, distinct=GIF_DISTINCT_COLORS)
    r = FrameRenderer(GRID, run.radius, goals=run.goals, pixels_per_metre=12, colors=cols)
    p, a, f = sample(run, np.array([1.6]))
    with Image.open(out) as im:
        im.seek(8)
        rgb = np.asarray(im.convert("RGB"))
    assert np.array_equal(rgb, r.render(p[0], a[0], f[0]))
    assert np.array_equal(rgb, r.render_at(run, 1.6))


def test_gif_too_long_raises_speedup_and_keeps_the_end(tmp_path):
    run = moving_run(duration=60.0, samples=61)
    with pytest.warns(UserWarning, match="max_frames"):
        out = save_gif(run, GRID, tmp_path / "long.gif", fps=10, max_frames=30, pixels_per_metre=10)
    with Image.open(out) as im:
        assert 2 <= im.n_frames <= 30
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    cols = C.robot_colors(3, distinct=GIF_DISTINCT_COLORS)
    assert (last[5, 75 - 2] == cols[0]).all()  # robot 0 reached x = 7.5 m at the end


def test_gif_palette_is_exact_for_many_robots():
    grid = GridMap(np.ones((30, 40), bool))
    cols = C.robot_colors(500, distinct=GIF_DISTINCT_COLORS)
    r = FrameRenderer(grid, 0.3, goals=grid.free_cells()[:500], pixels_per_metre=10, colors=cols)
    palette, bg, tables = indexed_style(r, 500)
    assert len(palette) <= 256 and bg.dtype == np.uint8
    assert np.array_equal(palette[tables["fill"]], cols)
    with pytest.raises(ConfigError, match="256"):
        indexed_style(FrameRenderer(grid, 0.3, pixels_per_metre=10), 500)


def test_gif_bad_arguments(tmp_path):
    run = moving_run()
    with pytest.raises(ConfigError):
        save_gif(run, GRID, tmp_path / "x.gif", fps=0)
    with pytest.raises(ConfigError):
        save_gif(run, GRID, tmp_path / "x.gif", speedup=-1)
    empty = Trajectory(np.zeros(0), np.zeros((0, 3, 2)), np.zeros((0, 3)))
    with pytest.raises(ConfigError, match="empty"):
        save_gif(empty, GRID, tmp_path / "x.gif")
