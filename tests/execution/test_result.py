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


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"status": "done"}, "status must be one of"),
        ({"finish_times": np.array([1.0, -2.0])}, "robot 1: finish time -2.0 s"),
        ({"finish_times": np.array([math.inf])}, "robot 0: finish time inf s"),
        ({"finish_times": ["soon"]}, "finish_times must be numbers"),
        ({"contacts": -1}, "contacts must be an int >= 0"),
        ({"steps": 2.5}, "steps must be an int"),
        ({"seed": True}, "seed must be an int"),
        ({"sim_time": math.nan}, "sim_time must be a finite number"),
        ({"wall_time": math.inf}, "wall_time must be a finite number"),
        ({"min_separation": math.nan}, "min_separation must be a number >= 0"),
        ({"trajectory": "path.npz"}, "trajectory must be a Trajectory"),
    ],
)
def test_bad_fields_raise_config_error(change, words):
    from mapf_gym.errors import ConfigError

    with pytest.raises(ConfigError, match=words):
        _result(**change)
    assert issubclass(ConfigError, ValueError)  # callers catching ValueError still work


def test_unfinished_and_never_near_are_accepted():
    r = _result(status="timeout", finish_times=[math.nan, 1.0], min_separation=math.inf)
    assert r.num_finished == 1 and r.to_dict()["min_separation"] is None
