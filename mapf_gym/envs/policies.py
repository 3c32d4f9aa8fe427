"""Policies over the envs' actions: the ADG executor itself, and uniformly random actions.

Both take the env and are callables from observations to actions: for the parallel env a
dict ``{agent: obs}`` to a dict ``{agent: action}`` (exactly what ``env.step`` takes), for
the joint Gymnasium env an observation array to a joint action.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mapf_gym.seeding import Seed, np_random


def _core(env: Any) -> Any:
    """The :class:`~mapf_gym.envs.core.ExecutionCore` of an env (unwrapping wrappers)."""
    base = getattr(env, "unwrapped", env)
    core = getattr(base, "core", None)
    if core is None:
        from mapf_gym.errors import ConfigError

        raise ConfigError(f"expected a mapf_gym env, got {type(env).__name__}")
    return core


def _out(env: Any, observations: Any, actions: np.ndarray) -> Any:
    """``actions`` ``[N, ...]`` as the env's action: a dict for the parallel env."""
    if isinstance(observations, dict):
        core = _core(env)
        index = {f"robot_{i}": i for i in range(core.num_robots)}
        return {a: actions[index[a]] for a in observations}
    return actions


class ADGPolicy:
    """The ADG executor as a policy: go on with the ADG, never hold or slow down.

    In the ``hold`` and ``speed`` modes this is exactly the executor's own behaviour, so an
    episode run with it gives bit for bit the AET of :func:`~mapf_gym.execution.execute`
    for the same plan, uncertainty and seed; in ``order`` mode it always yields, which is
    exactly the ``btpg`` executor. In ``velocity`` mode it sends the commands of
    a motion controller mirroring the executor's (an approximation: the executor's speed
    ceilings are not applied, and actions are float32).

    Args:
        env: a :class:`~mapf_gym.envs.MAPFExecParallelEnv` or :class:`~mapf_gym.envs.MAPFExecEnv`.
    """

    def __init__(self, env: Any):
        self.env = env
        self.core = _core(env)
        self.mode = self.core.cfg.action_mode
        self._ctrl: Any = None
        self._episode: Any = None

    def __call__(self, observations: Any) -> Any:
        """The actions for these observations (dict for the parallel env, else an array)."""
        n = self.core.num_robots
        if self.mode in ("hold", "order"):  # go on / yield: the executor's own rule
            acts = np.zeros(n, dtype=np.int64)
        elif self.mode == "speed":
            acts = np.ones((n, 1), dtype=np.float32)
        else:
            acts = self._velocity()
        if not isinstance(observations, dict) and self.mode == "speed":
            acts = acts.reshape(n)
        return _out(self.env, observations, acts)

    def _velocity(self) -> np.ndarray:
        from mapf_gym.sim import MotionController

        ex, robot = self.core.executor, self.core.robot
        if self._ctrl is None or self._episode is not ex.adg or ex.steps == 0:
            self._ctrl = MotionController(robot, ex.num_robots)
            self._episode = ex.adg
        w = ex.world
        v, om = self._ctrl.command(
            w.positions, w.angles, w.speeds, ex.mode, ex.targets, ex.target_angles
        )
        acts = np.stack([v / robot.max_speed, om / robot.max_angular_speed], axis=1)
        return np.clip(acts, -1.0, 1.0).astype(np.float32)


class RandomPolicy:
    """Uniformly random actions from every agent's action space, seeded.

    Args:
        env: a mapf_gym env (parallel or joint).
        seed: seed of the policy's own random stream.
    """

    def __init__(self, env: Any, seed: Seed = 0):
        self.env = env
        self.core = _core(env)
        self.mode = self.core.cfg.action_mode
        self.rng = np_random(seed)

    def __call__(self, observations: Any) -> Any:
        """Random actions for these observations."""
        n, rng = self.core.num_robots, self.rng
        if self.mode in ("hold", "order"):
            acts: np.ndarray = rng.integers(0, 2, size=n)
        elif self.mode == "speed":
            acts = rng.random((n, 1), dtype=np.float32)
        else:
            acts = rng.uniform(-1.0, 1.0, size=(n, 2)).astype(np.float32)
        if not isinstance(observations, dict) and self.mode == "speed":
            acts = acts.reshape(n)
        return _out(self.env, observations, acts)
