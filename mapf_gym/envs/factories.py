"""PettingZoo's factory functions: ``parallel_env``, ``raw_env`` (AEC), ``env`` (wrapped)."""

from __future__ import annotations

from typing import Any

from pettingzoo.utils import parallel_to_aec, wrappers
from pettingzoo.utils.env import AECEnv

from mapf_gym.envs.parallel import MAPFExecParallelEnv
from mapf_gym.envs.spaces import DISCRETE_MODES


def parallel_env(**kwargs: Any) -> MAPFExecParallelEnv:
    """The parallel env (see :class:`MAPFExecParallelEnv` for the keyword arguments)."""
    return MAPFExecParallelEnv(**kwargs)


def raw_env(**kwargs: Any) -> AECEnv:
    """The env in PettingZoo's AEC form (agents act in turn; a step runs after the last)."""
    return parallel_to_aec(MAPFExecParallelEnv(**kwargs))


def env(**kwargs: Any) -> AECEnv:
    """:func:`raw_env` with PettingZoo's order-enforcing and bounds-checking wrappers."""
    aec = raw_env(**kwargs)
    discrete = kwargs.get("action_mode", "hold") in DISCRETE_MODES
    aec = (
        wrappers.AssertOutOfBoundsWrapper(aec) if discrete else wrappers.ClipOutOfBoundsWrapper(aec)
    )
    return wrappers.OrderEnforcingWrapper(aec)
