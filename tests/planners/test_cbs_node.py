"""CBS nodes: which new constraints a path already obeys (so a branch need not replan it)."""

import numpy as np

from mapf_gym.planners.cbs_node import obeys
from mapf_gym.planners.cbs_reasoning import FINISH_AFTER, FINISH_BY, VERTEX, VERTEX_FROM
from mapf_gym.planners.constraints import GridPath


def test_obeys_length_and_from_then_on_constraints():
    cells = np.array([0, 1, 2, 2, 3])  # arrives at 4, parked at cell 3 for ever
    path = GridPath(cells, cells)
    assert obeys(path, ((FINISH_BY, 4, 0, 0), (VERTEX_FROM, 1, 2, 0)))
    assert not obeys(path, ((FINISH_BY, 3, 0, 0),))
    assert not obeys(path, ((VERTEX_FROM, 2, 3, 0),))  # still there at 3
    assert not obeys(path, ((VERTEX_FROM, 3, 9, 0),))  # parked there after the path ends
    assert not obeys(path, ((VERTEX, 7, 0, 0),))  # other kinds: replan to be safe
    assert not obeys(path, ((FINISH_AFTER, 9, 0, 0),))
