"""MAPF-LNS with an incrementally evaluated objective (a ``TrackedCost``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, random_instance
from mapf_gym.plan import validate
from mapf_gym.planners import CostTracker, TrackedCost, get

ROWS = ["." * 10] * 10
ROWS[3] = "..@@@@@@.."
ROWS[6] = "...@@@@@@."
GRID = GridMap.from_ascii("\n".join(ROWS))


def _weighted(plan, instance):
    """Robot i's arrival time counts i + 1 times."""
    return float(sum((i + 1) * p.cost() for i, p in enumerate(plan.paths)))


class _Tracker:
    """Keeps the weighted sum up to date; records the size of every update."""

    def __init__(self, log):
        self.costs, self.log = {}, log

    def update(self, paths):
        self.log.append(len(paths))
        self.costs.update({i: (i + 1) * p.cost() for i, p in paths.items()})

    def value(self):
        return float(sum(self.costs.values()))


class _Tracked:
    """The weighted sum as an objective with a tracker (and ``predict`` for whole plans)."""

    def __init__(self):
        self.log, self.warmed = [], 0

    def warm_up(self):
        self.warmed += 1

    def predict(self, plan, instance):
        raise AssertionError("the LNS must use the tracker, not whole-plan evaluation")

    def tracker(self, instance):
        return _Tracker(self.log)


@pytest.mark.parametrize("model", ["standard", "kinodynamic"])
def test_tracked_objective_gives_the_whole_plan_search(model):
    inst = random_instance(GRID, 12, np.random.default_rng(3))
    tracked = _Tracked()
    assert isinstance(tracked, TrackedCost) and isinstance(tracked.tracker(inst), CostTracker)
    opts = {"max_iterations": 60, "neighbourhood_size": 4}
    whole = list(get("lns", objective=_weighted, **opts).iter_solutions(
        inst, model=model, time_limit=30, seed=2))  # fmt: skip
    fast = list(get("lns", objective=tracked, **opts).iter_solutions(
        inst, model=model, time_limit=30, seed=2))  # fmt: skip
    assert [r.stats["objective"] for r in fast] == [r.stats["objective"] for r in whole]
    assert len(fast) >= 2  # the search improved the objective
    for r in fast:
        assert validate(r.plan, inst).valid
        assert r.stats["objective"] == pytest.approx(_weighted(r.plan, inst))
    # one update with every robot, then the changed robots (and their reverts) only
    assert tracked.log[0] == 12 and max(tracked.log[1:]) <= 4
    assert tracked.warmed == 1  # before the clock of the one solve


def test_soc_slack_bounds_the_repairs():
    inst = random_instance(GRID, 12, np.random.default_rng(0))
    socs = {}
    for slack in (0, None):
        lns = get("lns", objective=_weighted, soc_slack=slack, max_iterations=80)
        out = list(lns.iter_solutions(inst, time_limit=30, seed=1))
        objective = [r.stats["objective"] for r in out]
        assert len(out) >= 2 and all(a > b for a, b in zip(objective, objective[1:]))
        socs[slack] = [r.soc for r in out]
    assert all(a >= b for a, b in zip(socs[0], socs[0][1:]))  # never a costlier repair
    assert any(a < b for a, b in zip(socs[None], socs[None][1:]))  # unbounded: it happens
    with pytest.raises(ConfigError, match="soc_slack"):
        get("lns", soc_slack=-1)


@pytest.mark.parametrize("model", ["standard", "kinodynamic"])
def test_lexicographic_sum_of_costs_first_objective_among_ties(model):
    inst = random_instance(GRID, 12, np.random.default_rng(4))
    opts = {"max_iterations": 80, "neighbourhood_size": 4, "lexicographic": True}
    runs = {}
    for name, objective in (("whole", _weighted), ("tracked", _Tracked())):
        lns = get("lns", objective=objective, **opts)
        runs[name] = list(lns.iter_solutions(inst, model=model, time_limit=30, seed=5))
    keys = [(r.soc, r.stats["objective"]) for r in runs["tracked"]]
    assert keys == [(r.soc, r.stats["objective"]) for r in runs["whole"]]
    assert len(keys) >= 2 and all(a > b for a, b in zip(keys, keys[1:]))  # (soc, objective)
    for r in runs["tracked"]:
        assert validate(r.plan, inst).valid
        assert r.stats["objective"] == pytest.approx(_weighted(r.plan, inst))


def test_lexicographic_keeps_lower_soc_the_objective_would_reject():
    inst = random_instance(GRID, 12, np.random.default_rng(0))

    def anti_soc(plan, instance):  # prefers costlier plans
        return -plan.soc

    opts = {"objective": anti_soc, "max_iterations": 60, "neighbourhood_size": 4}
    strict = get("lns", soc_slack=0, **opts).solve(inst, time_limit=30, seed=1)
    lex = get("lns", lexicographic=True, **opts).solve(inst, time_limit=30, seed=1)
    assert strict.soc == strict.stats["initial_soc"]  # every lower-cost repair rejected
    assert lex.soc < lex.stats["initial_soc"] and lex.stats["objective"] == -lex.soc
    for bad in ({"objective": "soc"}, {"objective": anti_soc, "soc_slack": 1}):
        with pytest.raises(ConfigError, match="lexicographic"):
            get("lns", lexicographic=True, **bad)


def test_lex_stall_switches_to_the_objective_once_the_soc_stalls():
    inst = random_instance(GRID, 16, np.random.default_rng(1))
    opts = {"max_iterations": 150, "neighbourhood_size": 4, "lexicographic": True}
    runs = [
        list(get("lns", objective=_weighted, lex_stall=2, **opts).iter_solutions(
            inst, time_limit=30, seed=5))
        for _ in range(2)
    ]  # fmt: skip
    keys = [[(r.soc, r.stats["objective"]) for r in run] for run in runs]
    assert keys[0] == keys[1]  # same seed, same plans
    out = runs[0]
    switched = out[-1].stats["switched_at"]
    assert switched is not None and 8 <= switched < 150  # a sweep: 4 iterations of 4 robots
    assert all(a.soc >= b.soc for a, b in zip(out, out[1:]))  # repairs stay SoC-bounded
    after = [r.stats["objective"] for r in out if r.stats["iterations"] > switched]
    assert len(after) >= 3 and all(a > b for a, b in zip(after, after[1:]))
    for r in out:
        assert validate(r.plan, inst).valid
        assert r.stats["objective"] == pytest.approx(_weighted(r.plan, inst))
    lex = {"lexicographic": True}
    for bad in ({"lex_stall": 1}, *({**lex, "lex_stall": v} for v in (0, math.inf, True, "2"))):
        with pytest.raises(ConfigError, match="lex_stall"):
            get("lns", objective=_weighted, **bad)


def test_after_the_switch_the_objective_may_reject_a_lower_soc():
    inst = random_instance(GRID, 12, np.random.default_rng(0))

    def anti_soc(plan, instance):  # prefers costlier plans
        return -plan.soc

    opts = {"objective": anti_soc, "max_iterations": 120, "neighbourhood_size": 4,
            "lexicographic": True}  # fmt: skip
    lex = get("lns", **opts).solve(inst, time_limit=30, seed=1)
    out = list(get("lns", lex_stall=3, **opts).iter_solutions(inst, time_limit=30, seed=1))
    final = get("lns", lex_stall=3, **opts).solve(inst, time_limit=30, seed=1)
    switched = final.stats["switched_at"]
    assert "switched_at" not in lex.stats and switched is not None
    assert all(r.stats["iterations"] <= switched for r in out)  # nothing kept after it
    assert lex.soc < final.soc == out[-1].soc < final.stats["initial_soc"]
