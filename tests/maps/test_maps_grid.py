import numpy as np
import pytest

from mapf_gym.errors import MapFormatError
from mapf_gym.maps import GridMap

ASCII = """
..@.
.T..
@...
"""


def test_from_ascii_shape_and_cells():
    g = GridMap.from_ascii(ASCII, name="tiny")
    assert (g.width, g.height, g.name) == (4, 3, "tiny")
    assert g.num_free == 9
    assert not g.is_free(2, 0) and not g.is_free(1, 1) and not g.is_free(0, 2)
    assert g.is_free(3, 2)
    assert not g.is_free(-1, 0) and not g.is_free(4, 0) and not g.in_bounds(0, 3)


def test_ascii_round_trip():
    g = GridMap.from_ascii(ASCII)
    assert GridMap.from_ascii(g.to_ascii()) == g
    assert g.to_ascii().splitlines()[1] == ".@.."


def test_from_ascii_errors_name_the_row():
    with pytest.raises(MapFormatError) as info:
        GridMap.from_ascii("...\n..\n...")
    assert info.value.line == 2
    with pytest.raises(MapFormatError) as info:
        GridMap.from_ascii("...\n.x.")
    assert info.value.line == 2 and "'x'" in str(info.value)
    with pytest.raises(MapFormatError):
        GridMap.from_ascii("\n  \n")


def test_free_is_read_only_copy():
    arr = np.ones((2, 3), dtype=bool)
    g = GridMap(arr)
    arr[0, 0] = False
    assert g.free[0, 0]
    with pytest.raises(ValueError):
        g.free[0, 0] = False


def test_bad_arrays_rejected():
    with pytest.raises(MapFormatError):
        GridMap(np.ones(4, dtype=bool))
    with pytest.raises(MapFormatError):
        GridMap(np.ones((0, 3), dtype=bool))


def test_neighbours_and_table():
    g = GridMap.from_ascii(ASCII)
    assert g.neighbours(0, 0) == [(1, 0), (0, 1)]  # heading order N, E, S, W
    assert g.neighbours(1, 0) == [(0, 0)]
    table = g.neighbour_table()
    assert table is g.neighbour_table()  # cached
    for y in range(g.height):
        for x in range(g.width):
            expected = [g.index(*c) for c in g.neighbours(x, y)] if g.is_free(x, y) else []
            assert table[g.index(x, y)] == expected
    assert g.cell(g.index(3, 2)) == (3, 2)


def test_free_cells_and_hash_eq():
    g = GridMap.from_ascii(ASCII)
    cells = g.free_cells()
    assert cells.shape == (9, 2)
    assert all(g.is_free(x, y) for x, y in cells.tolist())
    same = GridMap(g.free.copy(), name="other name")
    assert same == g and hash(same) == hash(g)
    assert g != GridMap.from_ascii(ASCII.replace("@...", "....")) and g != "not a grid"
