"""IncrementalFeatures: the tracked features equal a fresh build_adg(...).features()."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.adg import build_adg
from mapf_gym.adg.incremental import TRACKED_FEATURES, IncrementalFeatures
from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, random_instance
from mapf_gym.planners import get

GRID = "\n".join(["........", ".@@..@..", "........", "...@....", "..@.....", "........"])


def _tracked(features: dict) -> dict:
    return {k: features[k] for k in TRACKED_FEATURES}


@pytest.mark.parametrize("model", ["standard", "rotation", "kinodynamic"])
def test_features_match_a_fresh_build_after_partial_updates(model):
    grid = GridMap.from_ascii(GRID)
    checked = 0
    for seed in range(6):
        inst = random_instance(grid, 6, np.random.default_rng(seed), random_headings=True)
        plans = [get("pp").solve(inst, model=model, time_limit=10, seed=s).plan for s in (0, 1)]
        if any(p is None for p in plans):
            continue
        tracked = IncrementalFeatures(inst)
        tracked.set_paths(dict(enumerate(plans[0].paths)))
        assert tracked.features() == _tracked(build_adg(plans[0], inst).features())
        # replace the paths in two groups: the features are the second plan's
        tracked.set_paths({r: plans[1].paths[r] for r in (1, 4)})
        tracked.set_paths({r: plans[1].paths[r] for r in (0, 2, 3, 5)})
        assert tracked.features() == _tracked(build_adg(plans[1], inst).features())
        # undo one group (the previous paths again: reused, not converted again)
        tracked.set_paths({r: plans[0].paths[r] for r in (0, 2, 3, 5)})
        tracked.set_paths({r: plans[0].paths[r] for r in (1, 4)})
        assert tracked.features() == _tracked(build_adg(plans[0], inst).features())
        checked += 1
    assert checked >= 2


def test_missing_paths_and_bad_robots_are_errors():
    grid = GridMap.from_ascii(GRID)
    inst = random_instance(grid, 3, np.random.default_rng(0))
    plan = get("pp").solve(inst, time_limit=10, seed=0).plan
    tracked = IncrementalFeatures(inst)
    tracked.set_paths({0: plan.paths[0]})
    with pytest.raises(ConfigError, match=r"no path set for robots \[1, 2\]"):
        tracked.features()
    with pytest.raises(ConfigError, match="out of range"):
        tracked.set_paths({3: plan.paths[0]})
