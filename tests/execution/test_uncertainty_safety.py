"""Execution stays safe under speed noise and actuation disturbance (smart plans, <= 100).

Safety rests on the controller's stopping curve bounding the *actual* speed (the executor
passes ``MotionController.speed_ceiling`` to ``World.step``) and on actuation errors that
vanish at rest. The 100-robot plan of every map is the densest case; two smaller plans check
that the same seed gives the same AET and that robots end on their goal centres.
"""

import re

import numpy as np
import pytest

from mapf_gym.execution import execute, make_executor
from mapf_gym.execution.runner import run_executor
from mapf_gym.maps import load_instance
from mapf_gym.plan.io import read_plan
from mapf_gym.robot import RobotModel
from mapf_gym.sim import ActuationDisturbance, SpeedNoise

NAME = re.compile(r"(?P<map>.+)-random-1-(?P<agents>\d+)\.paths\.txt$")

# ActuationDisturbance(0.05, 0.05): at full speed (0.5 m/s) velocity errors of 0.05 m/s per
# component (10 %) and turn-rate errors of 0.05 rad/s (3 deg/s), white at 10 Hz.
MODELS = {
    "speed-noise-0.2": lambda: SpeedNoise(0.2),
    "actuation-0.05": lambda: ActuationDisturbance(0.05, angular_std=0.05),
}
# How far from its goal centre a finished robot may rest, metres: speed noise leaves no
# lateral error (the position tolerance applies); sideways slip that comes late in a short
# final drive can leave ~2-3 cm (the executor accepts lateral offsets within its overshoot
# tolerance), far below the 0.15 m clearance between robots on neighbouring rest points.
END_ERROR = {"speed-noise-0.2": RobotModel().position_tolerance + 1e-3, "actuation-0.05": 0.05}


def _case(smart_plans, movingai, name):
    path = smart_plans / name
    m = NAME.match(name)
    instance = load_instance(
        movingai / "maps" / f"{m['map']}.map",
        movingai / "scens" / f"{m['map']}-random-1.scen",
        int(m["agents"]),
    )
    return read_plan(path), instance


def _densest(smart_plans):
    names = []
    for path in sorted(smart_plans.glob("*.paths.txt")):
        m = NAME.match(path.name)
        if m and int(m["agents"]) == 100:
            names.append(path.name)
    return names


@pytest.mark.slow
@pytest.mark.parametrize("model", sorted(MODELS))
def test_dense_smart_plans_execute_without_contact(smart_plans, movingai, model):
    names = _densest(smart_plans)
    assert len(names) >= 6
    for name in names:
        plan, instance = _case(smart_plans, movingai, name)
        res = execute(plan, instance, uncertainty=MODELS[model](), seed=0)
        where = f"{name} ({model}): {res.message}"
        assert res.status == "completed", where
        assert res.contacts == 0, where
        assert res.wall_contacts == 0, where
        assert res.min_separation >= 0.35, where
        assert res.num_finished == instance.num_robots, where


@pytest.mark.slow
@pytest.mark.parametrize("model", sorted(MODELS))
def test_same_seed_same_aet_and_robots_end_on_their_goals(smart_plans, movingai, model):
    plan, instance = _case(smart_plans, movingai, "maze-32-32-4-random-1-50.paths.txt")
    runs = []
    for seed in (3, 3, 4):
        ex = make_executor(plan, instance, uncertainty=MODELS[model](), seed=seed)
        res = run_executor(ex, seed=seed)
        assert res.status == "completed" and res.contacts == 0, res.message
        goals = (instance.goals + 0.5) * RobotModel().cell_size
        err = np.linalg.norm(ex.world.positions - goals, axis=1)
        assert err.max() <= END_ERROR[model], err.max()
        runs.append(res)
    assert runs[0].aet == runs[1].aet
    assert np.array_equal(runs[0].finish_times, runs[1].finish_times)
    assert runs[0].aet != runs[2].aet
