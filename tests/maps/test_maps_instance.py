import re

import numpy as np
import pytest

from mapf_gym.errors import ConfigError, InvalidInstanceError
from mapf_gym.maps import GridMap, Instance, random_instance

GRID = GridMap.from_ascii(
    """
....@
.@@.@
....@
@@@@@
....@
""",
    name="split",
)


def test_valid_instance_accessors():
    inst = Instance(GRID, [(0, 0), (3, 2)], [(3, 0), (0, 2)], start_headings=[1, 3])
    assert inst.num_robots == 2
    assert inst.start(1) == (3, 2) and inst.goal(0) == (3, 0)
    assert inst.start_heading(1) == 3
    assert Instance(GRID, [(0, 0)], [(1, 0)]).start_heading(0) == 0  # north by default
    with pytest.raises(ValueError):
        inst.starts[0, 0] = 5  # read-only


@pytest.mark.parametrize(
    ("starts", "goals", "headings", "words"),
    [
        ([(0, 0)], [(1, 0), (2, 0)], None, "1 starts but 2 goals"),
        ([(9, 0)], [(1, 0)], None, "robot 0: start (9, 0) is outside"),
        ([(0, 0)], [(1, 1)], None, "robot 0: goal (1, 1) is a blocked cell"),
        ([(0, 0), (0, 0)], [(1, 0), (2, 0)], None, "robots 0 and 1 share the start"),
        ([(0, 0), (1, 0)], [(2, 0), (2, 0)], None, "robots 0 and 1 share the goal"),
        ([(0, 0)], [(1, 0)], [4], "robot 0: start heading 4"),
        ([(0, 0)], [(1, 0)], [0, 1], "2 start headings for 1 robots"),
        ([0, 0], [1, 0], None, "shape"),
    ],
)
def test_invalid_instances_name_the_robot(starts, goals, headings, words):
    with pytest.raises(InvalidInstanceError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Instance(GRID, starts, goals, headings)


def test_empty_instance_and_subset():
    assert Instance(GRID, [], []).num_robots == 0
    inst = Instance(GRID, [(0, 0), (1, 0), (2, 0)], [(0, 2), (1, 2), (2, 2)], [0, 1, 2], "x")
    sub = inst.subset(2)
    assert sub.num_robots == 2 and sub.start_headings.tolist() == [0, 1] and sub.name == "x"
    with pytest.raises(InvalidInstanceError):
        inst.subset(4)


def test_random_instance_reproducible_and_connected():
    a = random_instance(GRID, 5, np.random.default_rng(7), random_headings=True)
    b = random_instance(GRID, 5, np.random.default_rng(7), random_headings=True)
    c = random_instance(GRID, 5, np.random.default_rng(8), random_headings=True)
    assert np.array_equal(a.starts, b.starts) and np.array_equal(a.goals, b.goals)
    assert np.array_equal(a.start_headings, b.start_headings)
    assert not (np.array_equal(a.starts, c.starts) and np.array_equal(a.goals, c.goals))
    # The largest component is the top 10-cell ring; the bottom strip has 4 cells.
    assert (np.concatenate([a.starts, a.goals])[:, 1] <= 2).all()
    assert random_instance(GRID, 3, np.random.default_rng(0)).start_headings is None


def test_random_instance_too_many_robots():
    with pytest.raises(InvalidInstanceError, match="cannot place 11 robots on 10"):
        random_instance(GRID, 11, np.random.default_rng(0))
    assert random_instance(GRID, 14, np.random.default_rng(0), connected=False).num_robots == 14


@pytest.mark.parametrize(
    ("starts", "words"),
    [
        ([(0.5, 0)], "robot 0: start (0.5, 0) is not a cell"),  # was truncated to (0, 0)
        ([(0, 0), (1, float("nan"))], "robot 1: start (1, nan) is not a cell"),
        ([(float("inf"), 0)], "robot 0: start (inf, 0) is not a cell"),
        ([(0, 0), (1, None)], "robot 1: start (1, nan)"),
        ([("0", "1")], "starts must be integers, got text"),
        ([(True, False)], "starts must be integers, got booleans"),
        ([(0, 1), (2,)], "rectangular array"),
    ],
)
def test_non_integer_coordinates_are_rejected(starts, words):
    goals = [(3, 0), (2, 0)][: len(starts)]
    with pytest.raises(InvalidInstanceError, match=re.escape(words)):
        Instance(GRID, starts, goals)


def test_whole_float_coordinates_are_fine_and_inputs_stay_writable():
    starts = np.array([[0.0, 0.0], [3.0, 2.0]])
    inst = Instance(GRID, starts, np.array([[3, 0], [0, 2]]), [1.0, 3.0])
    assert inst.starts.dtype == np.int64 and inst.starts.tolist() == [[0, 0], [3, 2]]
    assert inst.start_headings.tolist() == [1, 3]
    starts[0, 0] = 9.0  # the instance holds its own copy
    assert inst.start(0) == (0, 0)
    with pytest.raises(InvalidInstanceError, match=re.escape("robot 1: goal (0, 2.25)")):
        Instance(GRID, [(0, 0), (1, 0)], [(3, 0), (0, 2.25)])


@pytest.mark.parametrize(
    ("headings", "words"), [([1.5], "robot 0: start heading 1.5"), ([float("nan")], "nan")]
)
def test_non_integer_headings_are_rejected(headings, words):
    with pytest.raises(InvalidInstanceError, match=re.escape(words)):
        Instance(GRID, [(0, 0)], [(1, 0)], headings)


@pytest.mark.parametrize(
    ("num", "rng", "error", "words"),
    [
        (-1, np.random.default_rng(0), ConfigError, "num_robots must be >= 0, got -1"),
        (2.5, np.random.default_rng(0), ConfigError, "num_robots must be an integer, got 2.5"),
        (True, np.random.default_rng(0), ConfigError, "num_robots must be an integer"),
        (2, 7, ConfigError, "rng must be a numpy.random.Generator"),
        (2, np.random.RandomState(0), ConfigError, "got RandomState"),
        (11, np.random.default_rng(0), InvalidInstanceError, "cannot place 11 robots"),
    ],
)
def test_random_instance_checks_its_arguments(num, rng, error, words):
    with pytest.raises(error, match=re.escape(words)):
        random_instance(GRID, num, rng)


def test_random_instance_accepts_numpy_integers_and_zero():
    assert random_instance(GRID, np.int64(3), np.random.default_rng(1)).num_robots == 3
    assert random_instance(GRID, 0, np.random.default_rng(1)).num_robots == 0
