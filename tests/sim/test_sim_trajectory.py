"""Trajectory: validated on construction, saved and loaded, bad files named in the error."""

import math

import numpy as np
import pytest

from mapf_gym.errors import ConfigError, DataFormatError, DataNotFoundError
from mapf_gym.sim.trajectory import Trajectory


def _traj(goals=True, finished=True):
    t = np.array([0.0, 0.5, 1.0])
    pos = np.array([[[0.5, 0.5], [2.5, 0.5]], [[1.0, 0.5], [2.5, 1.0]], [[1.5, 0.5], [2.5, 1.5]]])
    ang = np.zeros((3, 2))
    return Trajectory(
        t,
        pos,
        ang,
        0.2,
        np.array([[1, 0], [2, 1]]) if goals else None,
        np.array([[0, 0], [0, 0], [1, 1]], bool) if finished else None,
    )


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"positions": np.zeros((3, 2))}, "positions must have shape"),
        ({"positions": np.zeros((2, 2, 2))}, "positions must have shape"),
        ({"angles": np.zeros((3, 3))}, "angles must have shape"),
        ({"finished": np.zeros((3, 1), bool)}, "finished must have shape"),
        ({"goals": np.zeros((3, 2))}, "goals must have shape"),
        ({"times": [0.0, 1.0, 0.5]}, "sample 2 is at 0.5 s"),
        ({"times": [0.0, math.nan, 1.0]}, "sample 1"),
        ({"radius": 0.0}, "radius"),
        ({"radius": math.inf}, "radius"),
        ({"radius": "big"}, "radius"),
    ],
)
def test_bad_trajectories_raise_config_error(change, words):
    base = _traj()
    kw = dict(
        times=base.times,
        positions=base.positions,
        angles=base.angles,
        radius=base.radius,
        goals=base.goals,
        finished=base.finished,
    )
    kw.update(change)
    with pytest.raises(ConfigError, match=words):
        Trajectory(**kw)


def test_resample_and_bad_rates():
    run = _traj()
    fine = run.resample(4.0)
    assert len(fine) == 5 and fine.positions[1, 0].tolist() == pytest.approx([0.75, 0.5])
    for fps in (0, -1.0, math.inf, math.nan, "10"):
        with pytest.raises(ConfigError, match="fps"):
            run.resample(fps)


@pytest.mark.parametrize(("goals", "finished"), [(True, True), (False, False)])
def test_save_load_round_trip(tmp_path, goals, finished):
    run = _traj(goals, finished)
    out = run.save(tmp_path / "run")  # numpy appends .npz: the returned path says so
    assert out == tmp_path / "run.npz" and out.exists()
    back = Trajectory.load(out)
    assert np.array_equal(back.times, run.times) and np.array_equal(back.positions, run.positions)
    assert back.radius == run.radius and len(back) == 3
    assert (back.goals is None) == (not goals) and (back.finished is None) == (not finished)
    if goals:
        assert np.array_equal(back.goals, run.goals) and np.array_equal(back.finished, run.finished)


def test_save_to_a_bad_place_names_the_path(tmp_path):
    with pytest.raises(ConfigError, match="nowhere"):
        _traj().save(tmp_path / "nowhere" / "run.npz")


def test_load_missing_file(tmp_path):
    with pytest.raises(DataNotFoundError, match="gone.npz"):
        Trajectory.load(tmp_path / "gone.npz")


def _bad_files(tmp_path):
    good = _traj().save(tmp_path / "good.npz")
    data = good.read_bytes()
    (tmp_path / "truncated.npz").write_bytes(data[: len(data) // 2])
    (tmp_path / "text.npz").write_text("not a trajectory\n")
    (tmp_path / "empty.npz").write_bytes(b"")
    np.save(tmp_path / "array.npy", np.zeros(3))
    np.savez(tmp_path / "nokeys.npz", times=np.zeros(2))
    np.savez(
        tmp_path / "shapes.npz",
        times=np.zeros(2),
        positions=np.zeros((3, 1, 2)),
        angles=np.zeros((3, 1)),
        radius=0.2,
    )
    (tmp_path / "adir.npz").mkdir()
    return {
        "truncated.npz": "not a readable trajectory",
        "text.npz": "not a readable trajectory",
        "empty.npz": "not a readable trajectory",
        "array.npy": "single .npy array",
        "nokeys.npz": "no positions, angles, radius array",
        "shapes.npz": "positions must have shape",
        "adir.npz": "is a directory",
    }


def test_load_bad_files_names_the_file(tmp_path):
    for name, words in _bad_files(tmp_path).items():
        with pytest.raises(DataFormatError, match=words) as info:
            Trajectory.load(tmp_path / name)
        assert info.value.path == str(tmp_path / name) and name in str(info.value)
