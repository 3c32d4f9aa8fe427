"""The ``order`` action mode: claims, masks in observations and infos, always-yield = btpg."""

import numpy as np
import pytest

from mapf_gym.envs import ADGPolicy, MAPFExecEnv, MAPFExecParallelEnv
from mapf_gym.envs.order import ORDER_FIELDS, ORDER_SIZE
from mapf_gym.errors import ConfigError
from mapf_gym.execution import execute
from mapf_gym.maps import GridMap
from mapf_gym.sim import CommunicationLatency, RandomDelay

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")
GRID = GridMap.from_ascii("\n".join(["........"] * 8), name="open-8")
KW = {"map": GRID, "num_robots": 10, "action_mode": "order", "decision_steps": 5}


def _mask_slice(env):
    (start, stop) = [
        (a, b) for name, a, b, _ in env.observation_layout.describe() if name == "action_mask"
    ][0]
    return slice(start, stop)


@pytest.mark.parametrize(
    "model", [RandomDelay(0.05, 5.0), RandomDelay(0.05, 3.0) + CommunicationLatency(0.3, 0.2)]
)
def test_always_yield_is_btpg_bit_for_bit(model):
    env = MAPFExecParallelEnv(**KW, uncertainty=model)
    obs, _ = env.reset(seed=5)
    policy = ADGPolicy(env)
    while env.agents:
        obs, _, _, _, infos = env.step(policy(obs))
    core = env.core
    ref = execute(
        core.plan, core.instance, uncertainty=model, seed=core.episode_seed, executor="btpg"
    )
    assert ref.status == "completed"
    assert [infos[a]["finish_time"] for a in env.possible_agents] == ref.finish_times.tolist()
    assert infos["robot_0"]["aet"] == ref.aet and core.executor.num_claims == 0


def test_masks_in_observations_infos_and_spaces_and_claims_follow_them():
    env = MAPFExecParallelEnv(**KW, uncertainty=RandomDelay(0.05, 5.0))
    names = [f[0] for f in env.observation_space("robot_0").fields]
    assert names[-7:] == [name for name, _, _ in ORDER_FIELDS]  # after the usual fields
    assert env.observation_space("robot_0").shape == (60 + ORDER_SIZE,)
    sl = _mask_slice(env)
    obs, infos = env.reset(seed=1)
    seen = claimed = 0
    while env.agents:
        for a in env.agents:
            mask = infos[a]["action_mask"]
            assert mask.dtype == np.int8 and mask.shape == (2,) and mask[0] == 1
            assert np.array_equal(obs[a][sl], mask) and obs[a] in env.observation_space(a)
        seen += sum(int(infos[a]["action_mask"][1]) for a in env.agents)
        acts = {a: int(infos[a]["action_mask"][1]) for a in env.agents}  # claim whenever legal
        obs, _, _, _, infos = env.step(acts)
        claimed += int(env.core.order.claimed.sum())
    assert seen > 0 and claimed > 0 and infos["robot_0"]["status"] == "completed"
    assert infos["robot_0"]["contacts"] == 0


def test_illegal_claims_are_no_ops():
    """Claiming exactly where the mask forbids it runs the same episode as always yielding."""
    runs = []
    for illegal in (False, True):
        env = MAPFExecParallelEnv(**KW, uncertainty=RandomDelay(0.05, 5.0))
        obs, infos = env.reset(seed=2)
        while env.agents:
            acts = {a: int(illegal and infos[a]["action_mask"][1] == 0) for a in env.agents}
            obs, _, _, _, infos = env.step(acts)
        runs.append([infos[a]["finish_time"] for a in env.possible_agents])
        assert env.core.executor.num_claims == 0
    assert runs[0] == runs[1]


def test_joint_view_masks_and_errors():
    env = MAPFExecEnv(**KW)
    obs, info = env.reset(seed=0)
    assert info["action_mask"].shape == (20,) and info["action_mask"].dtype == np.int8
    assert np.array_equal(env.action_masks(), info["action_mask"].astype(bool))
    assert np.array_equal(obs[:, _mask_slice(env)].reshape(-1), info["action_mask"])
    _, _, _, _, info = env.step(np.ones(10, dtype=np.int64))
    assert info["action_mask"].shape == (20,)
    hold = MAPFExecEnv(map=GRID, num_robots=2)
    hold.reset(seed=0)
    with pytest.raises(ConfigError, match="action_mode 'order' only"):
        hold.action_masks()
    with pytest.raises(ConfigError, match="needs an executor that takes claims"):
        MAPFExecParallelEnv(**KW, executor_options={"executor": "btpg"}).reset(seed=0)
    from mapf_gym.wrappers import DelayInjection

    with pytest.raises(ConfigError, match="DelayInjection cannot hold robots"):
        DelayInjection(MAPFExecParallelEnv(**KW), 0.1, 5)
