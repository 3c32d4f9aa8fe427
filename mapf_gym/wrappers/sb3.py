"""Parameter sharing for stable-baselines3: every robot an environment of one shared policy."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from mapf_gym.errors import DependencyNotInstalled

if TYPE_CHECKING:  # pragma: no cover
    from pettingzoo import ParallelEnv
    from stable_baselines3.common.vec_env import VecMonitor


def sb3_vec_env(
    num_envs: int = 1,
    *,
    num_cpus: int = 0,
    wrapper: Callable[[ParallelEnv], ParallelEnv] | None = None,
    **env_kwargs: Any,
) -> VecMonitor:
    """An SB3 ``VecEnv`` with one sub-environment per robot of ``num_envs`` parallel envs.

    SuperSuit's ``pettingzoo_env_to_vec_env_v1`` turns a
    :class:`~mapf_gym.envs.MAPFExecParallelEnv` into a vector of its agents (one policy
    acts for every robot: parameter sharing), ``concat_vec_envs_v1`` stacks ``num_envs``
    copies, and SB3's ``VecMonitor`` reports episode returns and lengths. Finished robots
    stay in the episode until it ends (the env's default), as SuperSuit needs a fixed set
    of agents.

    Args:
        num_envs: copies of the env (each seeded differently by SuperSuit).
        num_cpus: processes for the copies (0: all in this process).
        wrapper: applied to each parallel env before it is vectorised (e.g.
            :class:`~mapf_gym.wrappers.TeamReward`); ``None``: the env as it is.
        **env_kwargs: keyword arguments of :class:`~mapf_gym.envs.MAPFExecParallelEnv`.

    Raises:
        DependencyNotInstalled: without supersuit or stable-baselines3 (``mapf-gym[rl]``).

    >>> venv = sb3_vec_env(map="empty", num_robots=3)
    >>> venv.num_envs, venv.observation_space.shape
    (3, (60,))
    >>> venv.close()
    """
    try:
        import supersuit as ss
        from stable_baselines3.common.vec_env import VecMonitor
    except ImportError as exc:
        raise DependencyNotInstalled(exc.name or "supersuit", "rl") from exc
    from mapf_gym.envs import MAPFExecParallelEnv

    if env_kwargs.get("remove_finished"):
        from mapf_gym.errors import ConfigError

        raise ConfigError("parameter sharing needs a fixed set of agents: remove_finished=False")
    env = MAPFExecParallelEnv(**env_kwargs)
    vec = ss.pettingzoo_env_to_vec_env_v1(env if wrapper is None else wrapper(env))
    vec = ss.concat_vec_envs_v1(vec, num_envs, num_cpus=num_cpus, base_class="stable_baselines3")
    return VecMonitor(vec)
