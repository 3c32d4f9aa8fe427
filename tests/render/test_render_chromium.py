"""Open HTML replays in headless Chromium and check that they show (and play) the robots.

Skips when no Chromium binary is found (install with ``apt-get install -y chromium``, or
point ``MAPF_GYM_CHROMIUM`` at a binary).
"""

import os
import re
import shutil
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from mapf_gym.maps.grid import GridMap
from mapf_gym.render import colors as C
from mapf_gym.render import save_html
from mapf_gym.sim.trajectory import Trajectory

TIMEOUT_S = 90
NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_chromium():
    env = os.environ.get("MAPF_GYM_CHROMIUM")
    if env:
        return env if Path(env).exists() else shutil.which(env)
    for name in NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(
    CHROMIUM is None,
    reason="no Chromium binary on PATH (apt-get install -y chromium, or set MAPF_GYM_CHROMIUM)",
)


def run_chromium(tmp_path, url, *args, budget_ms=3000, window="1000,700"):
    """Run headless Chromium on ``url``; returns stdout. Never hangs (process-group kill)."""
    profile = tmp_path / f"profile-{len(list(tmp_path.glob('profile-*')))}"
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--hide-scrollbars",
        f"--user-data-dir={profile}",
        f"--window-size={window}",
        f"--virtual-time-budget={budget_ms}",
        *args,
        url,
    ]
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True, cwd=tmp_path
    )
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"chromium did not finish within {TIMEOUT_S} s on {url}")
    assert proc.returncode == 0, err.decode(errors="replace")[-2000:]
    return out.decode(errors="replace")


def body_attrs(dom):
    m = re.search(r"<body([^>]*)>", dom)
    assert m is not None, dom[:500]
    return dict(re.findall(r'([\w-]+)="([^"]*)"', m.group(1)))


def three_robots(samples=81, duration=8.0):
    """Robots 0 and 1 drive east / south, robot 2 waits and finishes half way."""
    grid = GridMap.from_ascii("""
    ........
    ..@@....
    ........
    ....@...
    ........
    """)
    t = np.linspace(0, duration, samples)
    pos = np.zeros((samples, 3, 2))
    ang = np.zeros((samples, 3))
    pos[:, 0] = np.stack([0.5 + t * 6.5 / duration, np.full(samples, 0.5)], 1)
    pos[:, 1] = np.stack([np.full(samples, 7.5), 0.5 + t * 4 / duration], 1)
    ang[:, 1] = np.pi / 2
    pos[:, 2] = [3.5, 2.5]
    ang[:, 2] = np.pi
    fin = np.zeros((samples, 3), bool)
    fin[samples // 2 :, 2] = True
    return grid, Trajectory(t, pos, ang, 0.3, np.array([[7, 0], [7, 4], [3, 4]]), fin)


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    grid, run = three_robots()
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    save_html(run, grid, path, fps=10)
    return path


@pytest.mark.parametrize("compress", [True, False])
def test_page_draws_robots(tmp_path, compress):
    grid, run = three_robots()
    replay = save_html(run, grid, tmp_path / "replay.html", fps=10, compress=compress)
    a = body_attrs(run_chromium(tmp_path, replay.as_uri() + "#paused&probe", "--dump-dom"))
    assert a.get("data-status") == "ready", a
    assert a["data-frames"] == "81" and a["data-frame"] == "0" and a["data-playing"] == "0"
    assert a["data-robots-drawn"] == "3"
    assert a["data-robots-visible"] == "3"  # each robot's colour sits at its own pose
    assert int(a["data-robot-pixels"]) > 3 * 50  # three discs of real size, not dots


def test_page_plays(replay, tmp_path):
    a = body_attrs(run_chromium(tmp_path, replay.as_uri(), "--dump-dom", budget_ms=2000))
    assert a.get("data-status") == "ready", a
    assert int(a["data-frame"]) >= 10  # 10 frames per simulated second, played at 1x
    fast = body_attrs(
        run_chromium(tmp_path, replay.as_uri() + "#speed=8", "--dump-dom", budget_ms=2000)
    )
    assert int(fast["data-frame"]) == 80 and fast["data-playing"] == "0"  # ran to the end
    assert fast["data-finished"] == "1"


def test_screenshot_shows_robot_colours(replay, tmp_path):
    shot = tmp_path / "shot.png"
    url = replay.as_uri() + "#paused&frame=60"
    run_chromium(tmp_path, url, f"--screenshot={shot}")
    a = body_attrs(run_chromium(tmp_path, url, "--dump-dom"))
    scale, left, top = (float(a[k]) for k in ("data-scale", "data-canvas-left", "data-canvas-top"))
    img = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    fills = C.robot_colors(3)
    counts = [int((np.abs(img - c).sum(axis=2) <= 6).sum()) for c in fills]
    assert min(counts[:2]) > 100, counts  # moving robots in their own colour
    faded = C.finished_fill(fills[2:3])[0]
    assert int((np.abs(img - faded).sum(axis=2) <= 6).sum()) > 100  # robot 2 has finished
    assert counts[2] < 20
    # Each robot's colour is centred where the world pose maps to (y grows downwards). At
    # frame 60 (t = 6 s): robot 0 at (5.375, 0.5) m, robot 1 at (7.5, 3.5) m, robot 2 fixed.
    expected = {0: (5.375, 0.5), 1: (7.5, 3.5), 2: (3.5, 2.5)}
    for i, (x, y) in expected.items():
        colour = faded if i == 2 else fills[i]
        ys, xs = np.nonzero(np.abs(img - colour).sum(axis=2) <= 6)
        assert abs(xs.mean() - (left + x * scale)) < 3, i
        assert abs(ys.mean() - (top + y * scale)) < 3, i


def test_thousand_robots_on_the_warehouse(movingai, tmp_path):
    from mapf_gym.maps.movingai import read_map

    grid = read_map(movingai / "maps" / "warehouse-10-20-10-2-1.map")
    rng = np.random.default_rng(0)
    n, samples = 1000, 200
    cells = grid.free_cells()[rng.choice(grid.num_free, n, replace=False)]
    t = np.arange(samples) * 0.1
    pos = np.broadcast_to(cells + 0.5, (samples, n, 2)).copy()
    pos[:, :, 0] += 0.3 * np.sin(t)[:, None]
    ang = np.broadcast_to(rng.uniform(-np.pi, np.pi, n), (samples, n))
    run = Trajectory(t, pos, ang, 0.175, cells[rng.permutation(n)])
    path = save_html(run, grid, tmp_path / "big.html", fps=10)
    a = body_attrs(
        run_chromium(
            tmp_path,
            path.as_uri() + "#paused&probe&frame=50",
            "--dump-dom",
            window="1700,900",
            budget_ms=5000,
        )
    )
    assert a.get("data-status") == "ready", a
    assert a["data-robots-drawn"] == "1000" and a["data-frame"] == "50"
    assert int(a["data-robots-visible"]) >= 990
