"""Wrappers of the mapf_gym environments (PettingZoo parallel API).

* :class:`DelayInjection`: random robot delays injected from outside the executor.
* :class:`EpisodeStatistics`: episode return, length, wall time and AET in the final infos.
* :class:`RecordReplay`: each episode saved as an offline HTML replay or a GIF.
* :class:`TeamReward`: every agent rewarded with the mean reward of all robots.
* :func:`sb3_vec_env`: the SuperSuit parameter-sharing set-up, an SB3 ``VecEnv``.
"""

from mapf_gym.wrappers.delays import DelayInjection
from mapf_gym.wrappers.replay import RecordReplay
from mapf_gym.wrappers.sb3 import sb3_vec_env
from mapf_gym.wrappers.statistics import EpisodeStatistics
from mapf_gym.wrappers.team import TeamReward

__all__ = ["DelayInjection", "EpisodeStatistics", "RecordReplay", "TeamReward", "sb3_vec_env"]
