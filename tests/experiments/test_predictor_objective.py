"""The AETPredictor as a planner objective: within-instance fits and the incremental tracker."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from mapf_gym.adg import build_adg
from mapf_gym.errors import ConfigError
from mapf_gym.experiments import AETPredictor
from mapf_gym.maps import GridMap, random_instance
from mapf_gym.planners import get

GRID = GridMap.from_ascii("\n".join(["." * 9, ".@@@.@@..", "." * 9, "..@@@.@@.", "." * 9]))


def test_within_instance_fit_recovers_the_slope_despite_instance_offsets():
    rng = np.random.default_rng(0)
    rows = []
    for i in range(6):  # across instances the offsets hide the slope (AET falls with soc)
        for _ in range(8):
            soc = rng.uniform(100, 200)
            rows.append({"instance": i, "soc": soc, "aet": 1000 - 300 * i + 0.5 * soc})
    table = pd.DataFrame(rows)
    table["soc"] += 200 * table["instance"]
    table["aet"] += 0.5 * 200 * table["instance"]
    across = AETPredictor(["soc"], degree=1, alpha=0).fit(table, table["aet"])
    within = AETPredictor(["soc"], degree=1, alpha=0).fit(table, table["aet"], table["instance"])
    slope = within.coef[0] / within.scale[0]
    assert slope == pytest.approx(0.5) and across.coef[0] < 0
    assert within.predict_matrix([[table["soc"].mean()]])[0] == pytest.approx(table["aet"].mean())


SETS = [("soc", "rotations", "conflict_pairs", "type2_edges"), ("critical_path_mean",),
        ("type2_edges_sparse",)]  # fmt: skip


@pytest.mark.parametrize("features", SETS)
def test_tracker_predicts_as_the_whole_plan(features):
    inst = random_instance(GRID, 6, np.random.default_rng(2))
    plans = [get("pp").solve(inst, time_limit=10, seed=s).plan for s in range(4)]
    table = pd.DataFrame([build_adg(p, inst).features() for p in plans])
    aet = np.arange(len(plans), dtype=float) + table["critical_path_mean"]
    model = AETPredictor(features, degree=2 if len(features) > 1 else 1).fit(table, aet)
    tracker = model.tracker(inst)
    tracker.update(dict(enumerate(plans[0].paths)))
    assert tracker.value() == pytest.approx(model.predict(plans[0], inst))
    tracker.update(dict(enumerate(plans[3].paths)))
    assert tracker.value() == pytest.approx(model.predict(plans[3], inst))
    with pytest.raises(ConfigError, match="fit or load"):
        AETPredictor(["soc"]).tracker(inst)


def test_lexicographic_lns_with_the_predictor_tracks_it_lazily():
    inst = random_instance(GRID, 6, np.random.default_rng(2))
    plans = [get("pp").solve(inst, time_limit=10, seed=s).plan for s in range(4)]
    table = pd.DataFrame([build_adg(p, inst).features() for p in plans])
    model = AETPredictor(["critical_path_mean"], degree=1).fit(table, 2 * table["soc"])
    opts = {"lexicographic": True, "max_iterations": 40, "neighbourhood_size": 3}
    tracked = list(get("lns", objective=model, **opts).iter_solutions(inst, time_limit=30))

    def whole(plan, instance):  # the same model, evaluated on whole plans
        return model.predict(plan, instance)

    plain = list(get("lns", objective=whole, **opts).iter_solutions(inst, time_limit=30))
    assert [r.stats["objective"] for r in tracked] == pytest.approx(
        [r.stats["objective"] for r in plain]
    )
    assert [r.soc for r in tracked] == [r.soc for r in plain]
    for r in tracked:
        assert r.stats["objective"] == pytest.approx(model.predict(r.plan, inst))
