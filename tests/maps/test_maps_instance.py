import numpy as np
import pytest

from mapf_gym.errors import InvalidInstanceError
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
