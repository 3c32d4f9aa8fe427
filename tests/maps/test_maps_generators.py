import numpy as np
import pytest

from mapf_gym.errors import ConfigError, DataNotFoundError
from mapf_gym.maps import read_map
from mapf_gym.maps.generate import generate_map, is_generatable, needs_seed, parse_map_name
from mapf_gym.maps.generators import (
    empty_map,
    maze_map,
    random_map,
    room_map,
    warehouse_map,
)
from mapf_gym.maps.instance import _largest_component


def connected(grid):
    return len(_largest_component(grid)) == grid.num_free


def test_empty_equals_benchmark(movingai):
    real = read_map(movingai / "maps" / "empty-32-32.map")
    gen = generate_map("empty-32-32")
    assert gen == real and gen.name == "empty-32-32"
    assert np.array_equal(gen.free, real.free)


def test_warehouse_equals_benchmark(movingai):
    real = read_map(movingai / "maps" / "warehouse-10-20-10-2-1.map")
    gen = generate_map("warehouse-10-20-10-2-1")
    assert (gen.width, gen.height) == (161, 63)
    assert np.array_equal(gen.free, real.free)
    assert gen.name == "warehouse-10-20-10-2-1"


def test_warehouse_other_sizes_follow_benchmark_dimensions():
    # MovingAI's warehouse-10-20-10-2-2 is 170 x 84 cells.
    g = warehouse_map(10, 20, 10, 2, 2)
    assert (g.width, g.height) == (170, 84)
    assert connected(g)
    assert warehouse_map(2, 1, 3, 1, 1, side_margin=0).to_ascii() == "\n".join(
        ["@@@@@@@@@", "@.......@", "@@@@.@@@@", "@.......@", "@@@@@@@@@"]
    )


def test_random_map_matches_family(movingai):
    real = read_map(movingai / "maps" / "random-64-64-10.map")
    for seed in range(3):
        g = generate_map("random-64-64-10", seed=seed)
        assert g.num_free == real.num_free == 3687  # floor(10% of 4096) obstacles
        assert connected(g)
    a, b = generate_map("random-64-64-10", seed=1), generate_map("random-64-64-10", seed=1)
    assert a == b and a != generate_map("random-64-64-10", seed=2)


def test_random_map_dense_stays_connected_and_options():
    g = random_map(32, 32, 30, np.random.default_rng(4))
    assert g.num_free == 1024 - 307 and connected(g)
    loose = random_map(20, 20, 40, np.random.default_rng(4), connected=False)
    assert loose.num_free == 240
    assert random_map(5, 5, 0, np.random.default_rng(0)).num_free == 25
    with pytest.raises(ConfigError, match="keeping the free space connected"):
        random_map(3, 3, 90, np.random.default_rng(0))
    with pytest.raises(ConfigError):
        random_map(3, 3, 100, np.random.default_rng(0))


def test_room_map_matches_family(movingai):
    real = read_map(movingai / "maps" / "room-64-64-16.map")
    lattice = np.zeros((64, 64), dtype=bool)
    lattice[::16, :] = True
    lattice[:, ::16] = True
    frees = []
    for seed in range(6):
        g = generate_map("room-64-64-16", seed=seed)
        assert connected(g)
        # Identical geometry away from the walls: room interiors free, posts blocked.
        assert np.array_equal(g.free[~lattice], real.free[~lattice])
        assert not g.free[::16, ::16].any()
        frees.append(g.num_free)
    # The benchmark has 3646 free cells (3600 + 46 doors); ours average within a few doors.
    assert abs(np.mean(frees) - real.num_free) < 12
    assert generate_map("room-64-64-16", seed=3) == generate_map("room-64-64-16", seed=3)


def test_room_map_closed_walls_still_connected():
    g = room_map(40, 40, 8, np.random.default_rng(1), door_prob=0.0, doors_per_wall=1)
    assert connected(g)
    # A spanning tree of 5 x 5 rooms opens exactly 24 single doors.
    assert g.num_free == 40 * 40 - (5 * 40 + 5 * 40 - 25) + 24
    with pytest.raises(ConfigError):
        room_map(10, 10, 1, np.random.default_rng(0))
    with pytest.raises(ConfigError):
        room_map(10, 10, 4, np.random.default_rng(0), door_prob=1.5)


def _maze_edges(free, cw, nx, ny):
    p = cw + 1
    edges = 0
    for j in range(ny):
        for i in range(nx):
            x0, y0 = 1 + i * p, 1 + j * p
            if i + 1 < nx and free[y0, x0 + cw]:
                edges += 1
            if j + 1 < ny and free[y0 + cw, x0]:
                edges += 1
    return edges


def test_maze_map_matches_family(movingai):
    real = read_map(movingai / "maps" / "maze-32-32-4.map")
    cells = np.zeros((32, 32), dtype=bool)  # maze cell interiors (period 5, offset 1)
    idx = np.array([k % 5 != 0 for k in range(32)])
    cells[np.ix_(idx, idx)] = True
    assert _maze_edges(real.free, 4, 7, 7) == 48  # the benchmark maze is a spanning tree
    for seed in range(4):
        g = generate_map("maze-32-32-4", seed=seed)
        assert connected(g)
        assert np.array_equal(g.free & cells, real.free & cells) and g.free[cells].all()
        assert not g.free[::5, ::5].any() and not g.free[0, :].any() and not g.free[:, 0].any()
        assert _maze_edges(g.free, 4, 7, 7) == 48
        assert abs(g.num_free - real.num_free) <= 12  # 790; only cropped edges vary
    assert maze_map(32, 32, 4, np.random.default_rng(5)) == maze_map(
        32, 32, 4, np.random.default_rng(5)
    )


def test_maze_other_widths():
    g = maze_map(33, 21, 2, np.random.default_rng(0))
    assert (g.width, g.height) == (33, 21) and connected(g)
    assert _maze_edges(g.free, 2, 11, 7) == 11 * 7 - 1
    with pytest.raises(ConfigError):
        maze_map(1, 10, 2, np.random.default_rng(0))


def test_names_and_errors():
    assert parse_map_name("random-64-64-10.map") == ("random", (64, 64, 10))
    assert is_generatable("maze-32-32-2") and not is_generatable("den312d")
    assert not is_generatable("room-64-64") and needs_seed("room-8-8-4")
    assert not needs_seed("empty-8-8")
    assert empty_map(5, 3).name == "empty-5-3" and empty_map(5, 3).num_free == 15
    with pytest.raises(DataNotFoundError, match="mapf-gym data fetch") as info:
        generate_map("den312d")
    assert "MAPF_GYM_DATA" in str(info.value)
    with pytest.raises(ConfigError, match="pattern"):
        generate_map("warehouse-10-20-10-2")
    with pytest.raises(ConfigError, match="pattern"):
        generate_map("empty-a-32")
    with pytest.raises(ConfigError, match="seed"):
        generate_map("random-32-32-10")
    with pytest.raises(ConfigError):
        empty_map(0, 3)
    g = generate_map("random-16-16-20", seed=np.random.default_rng(3))
    assert g.name == "random-16-16-20" and g.num_free == 256 - 51
