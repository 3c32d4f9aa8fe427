import json
import re

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.render import colors as C
from mapf_gym.render import save_html
from mapf_gym.render.html import decode_replay, encode_replay, position_quantum
from mapf_gym.render.sampling import frame_times, sample
from mapf_gym.sim.trajectory import Trajectory


def random_run(n=25, samples=40, seed=3, finished=True, goals=True):
    rng = np.random.default_rng(seed)
    grid = GridMap(rng.random((10, 14)) > 0.15)
    t = np.cumsum(rng.uniform(0.05, 0.3, samples)) - 0.05
    pos = rng.uniform(0, 10, (samples, n, 2)) * [1.4, 1.0]
    ang = rng.uniform(-7, 7, (samples, n))
    fin = np.cumsum(rng.random((samples, n)) < 0.05, axis=0) > 0 if finished else None
    g = grid.free_cells()[rng.choice(grid.num_free, n)] if goals else None
    return grid, Trajectory(t, pos, ang, 0.2, g, fin)


def page_data(text):
    m = re.search(r'<script type="application/json" id="replay-data">(.*?)</script>', text, re.S)
    assert m is not None
    return json.loads(m.group(1))


def test_html_is_self_contained(tmp_path):
    grid, run = random_run()
    out = save_html(run, grid, tmp_path / "replay.html", title="demo <run> & co")
    text = out.read_text(encoding="utf-8")
    assert "http://" not in text and "https://" not in text
    assert not re.search(r"\bsrc\s*=", text) and "<link" not in text and "@import" not in text
    assert "<canvas" in text and 'type="range"' in text and 'id="play"' in text
    assert "<title>demo &lt;run&gt; &amp; co</title>" in text
    data = page_data(text)
    assert data["robots"] == 25 and data["title"] == "demo <run> & co"
    assert data["colors"] == C.to_hex(C.robot_colors(25))
    assert data["goals"] == run.goals.reshape(-1).tolist()


@pytest.mark.parametrize("compress", [True, False])
def test_embedded_data_round_trips(tmp_path, compress):
    grid, run = random_run()
    out = save_html(run, grid, tmp_path / "replay.html", fps=7, compress=compress)
    data = page_data(out.read_text(encoding="utf-8"))
    got = decode_replay(data)
    times = frame_times(float(run.times[0]), float(run.times[-1]), 1 / 7)
    pos, ang, fin = sample(run, times)
    assert data["frames"] == len(times)
    assert np.allclose(got["times"], times, atol=1e-4)
    assert np.abs(got["positions"] - pos).max() <= data["quantum"] / 2 + 1e-5
    dang = np.angle(np.exp(1j * (got["angles"] - ang)))
    assert np.abs(dang).max() <= np.pi / 256 + 1e-5
    assert np.array_equal(got["finished"], fin)
    assert np.array_equal(got["free"], grid.free)


def test_optional_fields_and_errors(tmp_path):
    grid, run = random_run(finished=False, goals=False)
    data = encode_replay(run, grid, fps=10)
    assert data["fin"] is None and data["goals"] is None
    with pytest.raises(ConfigError):
        encode_replay(run, grid, fps=0)
    far = Trajectory(run.times, run.positions + 400.0, run.angles)
    with pytest.raises(ConfigError, match="robot 0"):
        encode_replay(far, grid, fps=10)
    assert position_quantum(14.0) == 0.01


def test_compressed_size_is_small_for_a_long_run(tmp_path):
    grid = GridMap(np.ones((40, 60), bool))
    n, samples = 200, 1500
    t = np.arange(samples) * 0.1
    rng = np.random.default_rng(1)
    start = rng.uniform(1, 39, (n, 2))
    vel = rng.choice([-0.5, 0.0, 0.5], (n, 2))
    pos = start[None] + np.clip(t[:, None, None], 0, 40) * vel[None] * 0.5
    run = Trajectory(t, np.clip(pos, 0.5, 39.5), np.zeros((samples, n)), 0.175)
    out = save_html(run, grid, tmp_path / "long.html")
    raw = n * samples * 5  # int16 x, y and uint8 angle per robot per frame
    assert out.stat().st_size < raw / 5
