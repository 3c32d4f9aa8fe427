import itertools

import numpy as np
import pytest

from mapf_gym.planners.cbs_heuristics import vertex_cover, weighted_vertex_cover


def _brute(n, edges):
    top = max(edges.values(), default=0)
    best = None
    for x in itertools.product(range(top + 1), repeat=n):
        if all(x[a] + x[b] >= w for (a, b), w in edges.items()):
            best = sum(x) if best is None else min(best, sum(x))
    return best or 0


@pytest.mark.parametrize("seed", range(25))
def test_weighted_cover_exact(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 7))
    edges = {}
    for a, b in itertools.combinations(range(n), 2):
        if rng.random() < 0.5:
            edges[(a, b)] = int(rng.integers(1, 4)) if seed % 2 else 1
    assert weighted_vertex_cover(edges) == _brute(n, edges)


def test_matching_bound_is_admissible_for_large_components():
    rng = np.random.default_rng(0)
    edges = {(a, b): 1 for a, b in itertools.combinations(range(9), 2) if rng.random() < 0.4}
    exact = weighted_vertex_cover(edges)
    assert exact == _brute(9, edges)
    assert 0 < weighted_vertex_cover(edges, max_exact=2) <= exact


def test_cover_ignores_zero_weights_and_self_loops():
    assert weighted_vertex_cover({(0, 1): 0, (2, 2): 3}) == 0
    assert weighted_vertex_cover({(1, 0): 2, (0, 1): 1}) == 2
    assert vertex_cover([(0, 1), (2, 3), (4, 5)]) == 3


def test_cover_memo_gives_the_fresh_answer():
    rng = np.random.default_rng(7)
    memo = {}
    for _ in range(20):
        edges = {(a, b): int(rng.integers(1, 3)) for a, b in itertools.combinations(range(6), 2)
                 if rng.random() < 0.4}  # fmt: skip
        edges[(10, 11)] = 2  # a component every call shares: memoised after the first
        assert weighted_vertex_cover(edges, memo=memo) == weighted_vertex_cover(edges)
    assert ((((10, 11), 2),), 2) in memo.items()
