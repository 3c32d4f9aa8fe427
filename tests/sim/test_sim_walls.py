"""Wall rectangles cover exactly the blocked cells."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mapf_gym.maps.grid import GridMap
from mapf_gym.sim.walls import blocked_rectangles, border_rectangles


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_rectangles_partition_blocked_cells(w, h, seed):
    free = np.random.default_rng(seed).random((h, w)) < 0.6
    grid = GridMap(free)
    cover = np.zeros((h, w), dtype=int)
    for x0, y0, x1, y1 in blocked_rectangles(grid).tolist():
        assert 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h
        cover[y0:y1, x0:x1] += 1
    assert np.array_equal(cover, (~free).astype(int))  # disjoint and exact


def test_warehouse_like_blocks_merge():
    free = np.ones((10, 20), dtype=bool)
    free[2:4, 3:13] = False
    free[6:8, 3:13] = False
    rects = blocked_rectangles(GridMap(free))
    assert rects.tolist() == [[3, 2, 13, 4], [3, 6, 13, 8]]


def test_border_encloses_map():
    rects = border_rectangles(4, 3)
    assert len(rects) == 4
    cover = np.zeros((5, 6), dtype=int)  # map plus a one-cell frame
    for x0, y0, x1, y1 in rects.tolist():
        cover[y0 + 1 : y1 + 1, x0 + 1 : x1 + 1] += 1
    inner = np.zeros((5, 6), dtype=int)
    inner[1:4, 1:5] = 1
    assert np.array_equal(cover + inner, np.ones((5, 6), dtype=int))
