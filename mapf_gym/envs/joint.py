"""The Gymnasium environment: the joint view of all robots (one array in, one array out)."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from mapf_gym.envs.config import EnvConfig
from mapf_gym.envs.core import ExecutionCore
from mapf_gym.envs.rendering import Renderer
from mapf_gym.envs.spaces import joint_action_space, render_modes, to_array
from mapf_gym.envs.views import CoreViews


class MAPFExecEnv(CoreViews, gymnasium.Env):
    """Robots executing a planned MAPF solution, as one Gymnasium agent acting for all.

    ## Description

    The same episodes as :class:`~mapf_gym.envs.MAPFExecParallelEnv` (instance, plan, ADG,
    pymunk robots; objective: the Average Execution Time), seen jointly: one observation
    array of all robots and one action for all robots.

    ## Action Space

    By ``action_mode``: ``"hold"``: ``MultiDiscrete([2] * N)`` (1 = hold robot i);
    ``"speed"``: ``Box(0, 1, (N,), float32)``; ``"velocity"``: ``Box(-1, 1, (N, 2),
    float32)`` (forward speed ``max(a0, 0) * max_speed``, turn rate ``a1 *
    max_angular_speed``); ``"order"``: ``MultiDiscrete([2] * N)`` (1 = robot i claims the
    undecided pass it waits to enter; ``info["action_mask"]`` and :meth:`action_masks` give
    the legal actions, flat ``[2 N]``).

    ## Observation Space

    ``Box(float32)`` of shape ``(N, 15 + 5 K + (2P + 1)^2)``: row i is robot i's
    observation, as in the parallel env (see ``env.unwrapped.observation_layout``).

    ## Rewards

    The sum over robots of the parallel env's rewards: ``-dt`` per unfinished robot per
    control step and ``-contact_penalty`` per contact, so the return is ``-AET * N`` without
    contacts.

    ## Starting State

    Robots at rest on the instance's starts.

    ## Episode End

    ``terminated`` when every robot is at rest on its goal; ``truncated`` at the executor's
    time limit or a stall (``info["truncation"]`` says which). The final info has ``aet``,
    ``makespan``, ``status``, ``contacts``, ``min_separation`` and ``finish_times``.

    ## Arguments

    The keyword arguments of :class:`~mapf_gym.envs.MAPFExecParallelEnv` (``map``,
    ``scen``, ``num_robots``, ``planner``, ``model``, ``robot``, ``uncertainty``,
    ``action_mode``, ``max_time``, ``decision_steps``, ...), passed through
    ``gymnasium.make("MAPFExec-warehouse-v0", num_robots=16, action_mode="speed")``.
    ``remove_finished`` is not available (the joint arrays keep every robot).

    ## Version History

    - v0: initial release.
    """

    metadata = {"render_modes": render_modes(), "render_fps": 10}

    def __init__(self, **kwargs: Any):
        self.cfg = EnvConfig.from_kwargs(kwargs)
        if self.cfg.remove_finished:
            from mapf_gym.errors import ConfigError

            raise ConfigError("remove_finished is for the parallel env (agents leave there)")
        self.render_mode = self.cfg.render_mode
        self._renderer = Renderer(self.cfg.render_mode, self.metadata["render_modes"])
        self.core = ExecutionCore(self.cfg)
        n = self.core.num_robots
        low, high = self.core.layout.bounds()
        self.observation_space = spaces.Box(
            np.tile(low, (n, 1)), np.tile(high, (n, 1)), dtype=np.float32
        )
        self.observation_space.fields = self.core.layout.describe()  # slices of each row
        self.action_space = joint_action_space(self.cfg.action_mode, n)
        self._live = np.ones(n, dtype=bool)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (``seed``: see the parallel env; ``options``: plan, instance)."""
        if seed is None and self._np_random is None:
            seed = 0  # every random choice flows from a seed
        super().reset(seed=seed)
        infos = self.core.reset(self.np_random, options)
        info = {k: v for k, v in infos[0].items() if k != "robot"}
        obs = self.core.observe()
        if self.core.order is not None:
            info["action_mask"] = self.action_masks().astype(np.int8)
        self._renderer.after_step(self.core)
        return obs, info

    def action_masks(self) -> np.ndarray:
        """The legal actions in ``order`` mode, flat bool ``[2 N]``.

        Robot i's yield is entry ``2 i``, its claim ``2 i + 1``, as sb3-contrib's
        ``MaskablePPO`` reads a ``MultiDiscrete`` mask.

        Raises:
            ConfigError: in the other action modes (every action is legal there).
        """
        if self.core.order is None:
            from mapf_gym.errors import ConfigError

            raise ConfigError("action masks exist in action_mode 'order' only")
        return self.core.order.mask.reshape(-1).astype(bool)

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """One decision for all robots (``decision_steps`` control steps)."""
        core = self.core
        if core.executor is None:
            raise RuntimeError("step() called before reset()")
        mode = self.cfg.action_mode
        rewards = core.apply(mode, to_array(mode, action, core.num_robots), self._live)
        obs = core.observe()
        terminated, truncated = core.completed, core.truncation is not None
        info: dict[str, Any] = {}
        if terminated or truncated:
            ends = core.end_infos()
            info = {k: v for k, v in ends[0].items() if k != "finish_time"}
            info["finish_times"] = core.executor.finish_times  # nan: unfinished
        if core.order is not None:
            info["action_mask"] = self.action_masks().astype(np.int8)
        self._renderer.after_step(core)
        return obs, float(rewards.sum()), terminated, truncated, info
