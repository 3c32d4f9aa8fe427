import numpy as np
import pytest

from mapf_gym.aliases import HEADING_ANGLES, HEADING_STEPS, heading_of_step, parse_heading
from mapf_gym.errors import (
    DataFormatError,
    DependencyNotInstalled,
    InvalidPlanError,
    MAPFGymError,
    MapFormatError,
)


def test_heading_steps_and_angles_agree():
    for h, (dx, dy) in enumerate(HEADING_STEPS.tolist()):
        assert heading_of_step(dx, dy) == h
        assert np.cos(HEADING_ANGLES[h]) == pytest.approx(dx, abs=1e-12)
        assert np.sin(HEADING_ANGLES[h]) == pytest.approx(dy, abs=1e-12)
    with pytest.raises(ValueError):
        heading_of_step(1, 1)


@pytest.mark.parametrize("text,h", [("north", 0), ("E", 1), ("2", 2), (3, 3), ("west", 3)])
def test_parse_heading(text, h):
    assert parse_heading(text) == h


@pytest.mark.parametrize("bad", ["up", 4, -1, "9"])
def test_parse_heading_rejects(bad):
    with pytest.raises(ValueError):
        parse_heading(bad)


def test_error_messages_name_file_and_line():
    err = MapFormatError("row 3 is short", "maps/x.map", 7)
    assert str(err).startswith("maps/x.map:7: map format error")
    assert isinstance(err, DataFormatError) and isinstance(err, MAPFGymError)
    assert isinstance(err, ValueError)
    many = InvalidPlanError([f"e{i}" for i in range(8)])
    assert "(+3 more)" in str(many) and many.errors[7] == "e7"
    dep = DependencyNotInstalled("ray", "ray")
    assert "pip install 'mapf-gym[ray]'" in str(dep) and isinstance(dep, ImportError)
