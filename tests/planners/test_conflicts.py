"""ConflictIndex.conflicts_of: the same conflicts as find_conflicts, from one compiled scan."""

import numpy as np

from mapf_gym.planners.conflict_index import ConflictIndex
from mapf_gym.planners.conflicts import Conflict, find_conflicts


def _random_path(rng, width, height):
    cells = [int(rng.integers(width * height))]
    for _ in range(int(rng.integers(0, 11))):
        x, y = cells[-1] % width, cells[-1] // width
        steps = [(x, y), (x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
        steps = [(a, b) for a, b in steps if 0 <= a < width and 0 <= b < height]
        a, b = steps[int(rng.integers(len(steps)))]
        cells.append(b * width + a)
    return np.array(cells, np.int64)


def test_conflicts_of_matches_find_conflicts():
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(400):
        n, k = int(rng.integers(2, 7)), int(rng.integers(0, 3))
        paths = [_random_path(rng, 4, 4) for _ in range(n)]
        index = ConflictIndex(n, k, np.array([p[-1] for p in paths]))
        for i, p in enumerate(paths):
            index.set(i, p)
        agent = int(rng.integers(n))
        others, _ = index.conflicting(agent)
        ids = [agent, *others.tolist()]
        expected = set()
        if len(others):
            for c in find_conflicts([paths[i] for i in ids], k):
                if 0 in (c.a, c.b):
                    a, b = ids[c.a], ids[c.b]
                    expected.add(Conflict(c.kind, a, b, c.cell, c.cell2, c.t_a, c.t_b))
        found = index.conflicts_of(agent)
        assert len(found) == len(set(found)) and set(found) == expected
        checked += len(found)
    assert checked > 100
