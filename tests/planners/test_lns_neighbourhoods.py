import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.planners.heuristics import DistanceCache
from mapf_gym.planners.lns_neighbourhoods import (
    AdaptiveWeights,
    PathTable,
    agent_neighbourhood,
    intersection_neighbourhood,
    random_neighbourhood,
)


def test_path_table_add_remove_and_parking():
    table = PathTable(6, horizon=2)
    table.add(0, np.array([0, 1, 2, 3]))
    table.add(1, np.array([5, 4]))
    assert table.agents_at(1, 1) == [0]
    assert table.agents_at(3, 10) == [0]  # parked at its goal
    assert table.agents_at(3, 2) == []
    assert table.agents_visiting(4) == {1}
    table.remove(0)
    assert table.agents_at(1, 1) == [] and table.agents_at(3, 10) == []
    assert table.agents_visiting(4) == {1}


def test_random_neighbourhood():
    rng = np.random.default_rng(0)
    hood = random_neighbourhood(10, 4, rng)
    assert len(set(hood)) == 4 and hood == sorted(hood)
    assert random_neighbourhood(3, 8, rng) == [0, 1, 2]


def _corridor_setup():
    # robot 0 detours around robot 1 parked in the middle of a 2-row corridor
    grid = GridMap.from_ascii("......\n......")
    nbr = grid.neighbour_array()
    cache = DistanceCache(grid)
    paths = [np.array([0, 1, 7, 8, 9, 3, 4, 5]), np.array([2])]
    goals = [5, 2]
    dists = [cache.get(g) for g in goals]
    table = PathTable(12)
    for i, p in enumerate(paths):
        table.add(i, p)
    delays = np.array([len(p) - 1 - int(d[p[0]]) for p, d in zip(paths, dists)])
    return grid, nbr, paths, dists, table, delays


def test_agent_neighbourhood_finds_blocker():
    grid, nbr, paths, dists, table, delays = _corridor_setup()
    assert delays.tolist() == [2, 0]
    seen = set()
    for seed in range(20):
        tabu = set()
        hood = agent_neighbourhood(
            paths, delays, dists, nbr, table, 4, np.random.default_rng(seed), tabu
        )
        assert hood[0] == 0 and tabu == {0}
        seen.update(hood)
    assert 1 in seen  # some walk along the straight row meets the parked robot


def test_agent_neighbourhood_no_delay():
    grid, nbr, paths, dists, table, _ = _corridor_setup()
    tabu = {1}
    assert (
        agent_neighbourhood(
            paths, np.zeros(2), dists, nbr, table, 4, np.random.default_rng(0), tabu
        )
        == []
    )


def test_intersection_neighbourhood():
    grid = GridMap.from_ascii(".....\n.@.@.\n.....")
    table = PathTable(15)
    table.add(0, np.array([0, 1, 2]))
    table.add(1, np.array([14, 13, 12]))
    hood = intersection_neighbourhood(grid.neighbour_table(), table, 2, np.random.default_rng(0))
    assert hood == [0, 1]


def test_adaptive_weights():
    w = AdaptiveWeights(3, reaction=0.5, decay=0.1)
    w.update(0, 8, 4)
    assert w.weights[0] == pytest.approx(0.5 * 2 + 0.5)
    w.update(1, 0, 4)
    assert w.weights[1] == pytest.approx(0.9)
    rng = np.random.default_rng(0)
    picks = [w.choose(rng) for _ in range(2000)]
    assert picks.count(0) > picks.count(1)
    with pytest.raises(ConfigError):
        AdaptiveWeights(3, reaction=2.0)
