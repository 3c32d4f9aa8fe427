"""Every third-party plan of ../shared/smart-plans with up to 100 robots executes safely."""

import re

import pytest

from mapf_gym.execution import execute
from mapf_gym.maps import load_instance
from mapf_gym.plan.io import read_plan
from mapf_gym.sim import RandomDelay

NAME = re.compile(r"(?P<map>.+)-random-1-(?P<agents>\d+)\.paths\.txt$")


def _plans(smart_plans):
    out = []
    for path in sorted(smart_plans.glob("*.paths.txt")):
        m = NAME.match(path.name)
        if m and int(m["agents"]) <= 100:
            out.append((path, m["map"], int(m["agents"])))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("delays", [False, True], ids=["no-delays", "random-delays"])
def test_smart_plans_up_to_100_robots_execute_without_contact(smart_plans, movingai, delays):
    plans = _plans(smart_plans)
    assert len(plans) >= 15
    model = RandomDelay(prob_per_second=0.02, duration=3.0) if delays else None
    for path, map_name, agents in plans:
        instance = load_instance(
            movingai / "maps" / f"{map_name}.map",
            movingai / "scens" / f"{map_name}-random-1.scen",
            agents,
        )
        res = execute(read_plan(path), instance, uncertainty=model, seed=0)
        where = f"{path.name} (delays={delays}): {res.message}"
        assert res.status == "completed", where
        assert res.contacts == 0, where
        assert res.min_separation >= 0.35, where
        assert res.num_finished == agents and res.aet > 0, where
