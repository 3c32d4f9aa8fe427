import numpy as np
import pytest

from mapf_gym.envs import ADGPolicy, MAPFExecParallelEnv
from mapf_gym.errors import ConfigError
from mapf_gym.wrappers import DelayInjection, EpisodeStatistics, RecordReplay, sb3_vec_env

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def _episode(env, seed=0):
    obs, _ = env.reset(seed=seed)
    policy = ADGPolicy(env)
    while env.agents:
        obs, rew, term, trunc, infos = env.step(policy(obs))
    return infos


@pytest.mark.parametrize("mode", ["hold", "speed"])
def test_delays_make_the_execution_slower_and_stay_safe(mode):
    base = _episode(MAPFExecParallelEnv(map="empty", num_robots=5, action_mode=mode), seed=4)
    env = DelayInjection(MAPFExecParallelEnv(map="empty", num_robots=5, action_mode=mode), 0.1, 10)
    late = _episode(env, seed=4)
    assert late["robot_0"]["aet"] > base["robot_0"]["aet"]
    assert late["robot_0"]["contacts"] == 0 and late["robot_0"]["status"] == "completed"
    assert late["robot_0"]["aet"] == _episode(env, seed=4)["robot_0"]["aet"]  # seeded


def test_delay_arguments_are_checked():
    env = MAPFExecParallelEnv(map="empty", num_robots=1)
    with pytest.raises(ConfigError, match="probability must be in"):
        DelayInjection(env, 1.5, 3)
    with pytest.raises(ConfigError, match="duration must be an int >= 1"):
        DelayInjection(env, 0.1, 0)


def test_statistics_report_the_return_and_the_aet():
    env = EpisodeStatistics(MAPFExecParallelEnv(map="empty", num_robots=4))
    infos = _episode(env, seed=1)
    ep = infos["robot_0"]["episode"]
    h = env.history[-1]
    assert h["return"] == pytest.approx(-4 * h["aet"]) and ep["aet"] == h["aet"]
    assert ep["l"] == h["length"] > 0 and h["status"] == "completed"
    _episode(env, seed=2)
    assert len(env.history) == 2


def test_replay_writes_gifs_every_other_episode(tmp_path):
    env = RecordReplay(MAPFExecParallelEnv(map="empty", num_robots=2), tmp_path, "gif", every=2)
    for s in range(3):
        _episode(env, seed=s)
    assert [p.name for p in env.paths] == ["replay-0.gif", "replay-2.gif"]
    assert all(p.stat().st_size > 0 for p in env.paths)
    with pytest.raises(ConfigError, match="fmt must be"):
        RecordReplay(env, tmp_path, "mp4")


def test_sb3_vec_env_shares_one_policy_over_every_robot():
    venv = sb3_vec_env(2, map="empty", num_robots=3, action_mode="speed")
    assert venv.num_envs == 6
    obs = venv.reset()
    assert obs.shape == (6, 60)
    obs, rew, done, infos = venv.step(np.ones((6, 1), dtype=np.float32))
    assert rew.shape == (6,) and (rew <= 0).all()
    venv.close()
    with pytest.raises(ConfigError, match="fixed set of agents"):
        sb3_vec_env(map="empty", remove_finished=True)


def test_sb3_vec_env_with_team_reward_in_order_mode():
    """Every robot of one env gets the same (mean) reward; order-mode actions are claims."""
    from mapf_gym.wrappers import TeamReward

    venv = sb3_vec_env(1, map="empty", num_robots=4, action_mode="order", wrapper=TeamReward)
    obs = venv.reset()
    assert obs.shape == (4, 68)
    for _ in range(5):
        obs, rew, done, infos = venv.step(np.ones(4, dtype=np.int64))
        assert np.allclose(rew, rew[0]) and rew[0] < 0
    venv.close()
