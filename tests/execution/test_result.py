import json
import math

import numpy as np
import pytest

from mapf_gym.execution.result import ExecutionResult


def _result(**kw):
    base = dict(
        status="completed",
        finish_times=np.array([2.0, 4.0, 9.0]),
        contacts=0,
        wall_contacts=1,
        min_separation=0.6,
        sim_time=9.1,
        wall_time=0.5,
        steps=91,
        num_actions=12,
        features={"num_type2_edges": 3, "num_robots": 99},
    )
    base.update(kw)
    return ExecutionResult(**base)


def test_aet_and_makespan():
    r = _result()
    assert r.aet == 5.0 and r.makespan == 9.0 and r.num_finished == 3 and r.completed
    assert r.real_time_factor == pytest.approx(18.2)


def test_unfinished_robots_make_aet_nan_and_json_null():
    r = _result(status="stalled", finish_times=np.array([2.0, math.nan]), message="deadlock")
    assert math.isnan(r.aet) and math.isnan(r.makespan) and r.num_finished == 1
    d = r.to_dict()
    assert d["aet"] is None and d["finish_times"] == [2.0, None]
    json.dumps(d, allow_nan=False)


def test_to_dict_has_cli_keys_and_features_without_clobbering():
    d = _result().to_dict()
    for key in (
        "aet",
        "makespan",
        "status",
        "contacts",
        "wall_contacts",
        "min_separation",
        "sim_time",
        "wall_time",
        "finish_times",
        "num_type2_edges",
    ):
        assert key in d
    assert d["num_robots"] == 3 and d["adg_num_robots"] == 99  # a clashing feature: prefixed
    assert "AET" in _result().summary()


def test_bad_status_rejected():
    with pytest.raises(ValueError):
        _result(status="done")
