"""A shared team reward: every agent gets the mean reward of all robots in the step."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.wrappers import BaseParallelWrapper


class TeamReward(BaseParallelWrapper):
    """Replaces each agent's reward by the mean over every robot of the env step.

    The env's own rewards are per robot (``-dt`` while unfinished, minus contact
    penalties), so a policy shared by all robots (parameter sharing) is rewarded for
    getting *its* robot home. With this wrapper every agent gets the team's mean reward,
    whose sum over an episode is ``-AET`` (without contacts): the objective itself. That
    matters when one robot's action helps or hurts the others, as a pass claimed in the
    ``order`` action mode does. The mean is over all robots, finished or removed ones
    included (their reward is 0).

    Args:
        env: a :class:`~mapf_gym.envs.MAPFExecParallelEnv` (or a wrapper of it).

    >>> from mapf_gym.envs import ADGPolicy, MAPFExecParallelEnv
    >>> env = TeamReward(MAPFExecParallelEnv(map="empty", num_robots=3))
    >>> obs, _ = env.reset(seed=0)
    >>> policy, total = ADGPolicy(env), 0.0
    >>> while env.agents:
    ...     obs, rewards, term, trunc, infos = env.step(policy(obs))
    ...     total += rewards["robot_0"]
    >>> round(-total, 6) == round(infos["robot_0"]["aet"], 6)
    True
    """

    def step(self, actions: dict[str, Any]) -> Any:
        """Step the env; every agent's reward is the mean of all robots' rewards."""
        obs, rewards, term, trunc, infos = self.env.step(actions)
        mean = sum(rewards.values()) / len(self.env.possible_agents)
        return obs, dict.fromkeys(rewards, mean), term, trunc, infos
