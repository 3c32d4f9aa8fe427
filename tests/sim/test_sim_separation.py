"""NeighbourList: every pair within the reach, list growth, exactness below the horizon."""

import math

import numpy as np
import pytest

from mapf_gym.sim.separation import NeighbourList


def _brute_pairs(pos, reach):
    d = np.hypot(*(pos[:, None, :] - pos[None, :, :]).transpose(2, 0, 1))
    i, j = np.nonzero(np.triu(d < reach, k=1))
    return set(zip(i.tolist(), j.tolist())), d[np.triu_indices(len(pos), k=1)].min()


@pytest.mark.parametrize("seed", range(4))
def test_lists_exactly_the_pairs_within_reach(seed):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 12, (150, 2))
    nl = NeighbourList(12.0, 12.0, horizon=1.0)
    nl.reset(len(pos))
    best = nl.rebuild(pos)
    got = {tuple(sorted(p)) for p in nl.pairs[: nl.count].tolist()}
    want, true_min = _brute_pairs(pos, nl.reach)
    assert got == want
    assert best == pytest.approx(true_min)


def test_grows_when_crowded():
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, 1.0, (100, 2))  # all within reach of each other: 4950 pairs
    nl = NeighbourList(5.0, 5.0, horizon=1.0)
    nl.reset(len(pos))
    nl.rebuild(pos)
    assert nl.count == 100 * 99 // 2 and len(nl.pairs) >= nl.count


def test_positions_outside_the_map_are_clamped_not_lost():
    pos = np.array([[-3.0, -3.0], [-3.2, -3.0], [50.0, 50.0]])
    nl = NeighbourList(4.0, 4.0, horizon=1.0)
    nl.reset(3)
    assert nl.rebuild(pos) == pytest.approx(0.2)


def test_fewer_than_two_robots():
    nl = NeighbourList(4.0, 4.0, horizon=1.0)
    nl.reset(1)
    assert nl.rebuild(np.array([[1.0, 1.0]])) == math.inf and nl.count == 0
