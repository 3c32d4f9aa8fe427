"""IncrementalFeatures: the tracked features equal a fresh build_adg(...).features()."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.adg import build_adg
from mapf_gym.adg.incremental import TRACKED_FEATURES, IncrementalFeatures
from mapf_gym.errors import ConfigError, InvalidPlanError
from mapf_gym.maps import GridMap, random_instance
from mapf_gym.plan import Plan, RobotPath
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


class _Checked:
    """An LNS objective whose tracker checks every value against a fresh ADG build."""

    def __init__(self, names):
        self.names, self.checked, self.trackers = names, 0, []

    def predict(self, plan, instance):
        raise AssertionError("the LNS must use the tracker")

    def tracker(self, instance):
        outer = self

        class Tracker:
            def __init__(self):
                self.features = IncrementalFeatures(instance)
                self.paths = {}
                outer.trackers.append(self.features)

            def update(self, paths):
                self.paths.update(paths)
                self.features.set_paths(paths)

            def value(self):
                plan = Plan(tuple(self.paths[i] for i in range(instance.num_robots)))
                fresh = _tracked(build_adg(plan, instance).features())
                got = self.features.features(outer.names)
                assert got == {k: fresh[k] for k in outer.names}
                outer.checked += 1
                return got["critical_path_mean"]

        return Tracker()


@pytest.mark.parametrize("model", ["standard", "rotation", "kinodynamic"])
def test_chains_from_the_first_change_equal_a_fresh_build_over_lns_repairs(model):
    grid = GridMap.from_ascii("\n".join(["." * 9] * 3 + ["..@@@@@.."] + ["." * 9] * 3))
    inst = random_instance(grid, 12, np.random.default_rng(2), random_headings=True)
    objective = _Checked(("critical_path_mean", "dependency_delay_mean", "makespan"))
    lns = get("lns", objective=objective, max_iterations=150, neighbourhood_size=3)
    lns.solve(inst, model=model, time_limit=60, seed=0)
    stats = objective.trackers[0].stats
    assert objective.checked >= 20 and stats["chain_evaluations"] == objective.checked
    # the repairs kept some robots' early actions: their chains were not computed again
    assert 0 < stats["reused_actions"] < stats["actions"]
    with pytest.raises(ConfigError, match="not tracked"):
        objective.trackers[0].features(["critical_path"])


@pytest.mark.parametrize("model", ["standard", "rotation", "kinodynamic"])
@pytest.mark.parametrize("split", [True, False])
def test_compiled_conversion_equals_the_vectorised_one(model, split):
    grid = GridMap.from_ascii(GRID)
    for seed in range(10):
        inst = random_instance(grid, 6, np.random.default_rng(seed), random_headings=True)
        plan = get("pp").solve(inst, model=model, time_limit=10, seed=0).plan
        if plan is not None:
            break
    tracked = IncrementalFeatures(inst, split_moves=split)
    paths, robots = dict(enumerate(plan.paths)), [0, 2, 3, 5]
    fast, checked = tracked._convert(paths, robots), tracked._convert_checked(paths, robots)
    assert [r for r, _, _ in fast] == robots == [r for r, _, _ in checked]
    for (_, arrays, sums), (_, want, want_sums) in zip(fast, checked, strict=True):
        assert all(np.array_equal(a, b) and a.dtype == b.dtype for a, b in zip(arrays, want))
        assert tuple(map(float, sums)) == tuple(map(float, want_sums))
    assert sum(len(a[0]) for _, a, _ in fast) > 10


def test_a_path_off_its_start_still_names_the_robot():
    grid = GridMap.from_ascii(GRID)
    inst = random_instance(grid, 3, np.random.default_rng(0))
    plan = get("pp").solve(inst, time_limit=10, seed=0).plan
    tracked = IncrementalFeatures(inst)
    with pytest.raises(InvalidPlanError, match=r"^invalid plan: robot 1: plan starts at"):
        tracked.set_paths({2: plan.paths[2], 1: plan.paths[0]})
    p = plan.paths[2]  # a jump of two cells, robot 2 given second: named by its own id
    jumping = RobotPath(p.cells[[0, -1]], np.array([0.0, 1.0]))
    assert np.abs(np.diff(jumping.cells, axis=0)).sum() > 1
    with pytest.raises(InvalidPlanError, match=r"^invalid plan: robot 2: jumps from"):
        tracked.set_paths({0: plan.paths[0], 2: jumping})
