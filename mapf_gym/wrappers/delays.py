"""Random delays injected by a wrapper: a delayed robot is held whatever its agent says."""

from __future__ import annotations

from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from mapf_gym.errors import ConfigError
from mapf_gym.numbers import check_int
from mapf_gym.seeding import Seed, np_random

_STOP = {"hold": 1, "speed": np.zeros(1, dtype=np.float32), "velocity": np.zeros(2, np.float32)}


class DelayInjection(BaseParallelWrapper):
    """Each env step, each moving robot starts a delay with probability ``probability``.

    A delayed robot's action is replaced by "stop" (hold in ``hold`` mode, speed 0 in
    ``speed`` mode, zero commands in ``velocity`` mode) for ``duration`` env steps; in the
    ``hold`` and ``speed`` modes the ADG still keeps the others safe. ``infos[agent]
    ["delayed"]`` says whether the robot was held back in that step. The delays draw from
    the wrapper's own stream, seeded at ``reset(seed=...)`` (else from ``seed``).

    Args:
        env: a :class:`~mapf_gym.envs.MAPFExecParallelEnv` (or a wrapper of it).
        probability: chance per robot and env step that a delay starts, in ``[0, 1]``.
        duration: env steps a delay lasts (``>= 1``).
        seed: seed of the delays when ``reset`` gets none.

    >>> from mapf_gym.envs import ADGPolicy, MAPFExecParallelEnv
    >>> env = DelayInjection(MAPFExecParallelEnv(map="empty", num_robots=3), 0.05, 20)
    >>> obs, infos = env.reset(seed=0)
    >>> policy = ADGPolicy(env)
    >>> delayed = 0
    >>> while env.agents:
    ...     obs, rewards, term, trunc, infos = env.step(policy(obs))
    ...     delayed += sum(i.get("delayed", False) for i in infos.values())
    >>> delayed > 0, infos["robot_0"]["status"]
    (True, 'completed')
    """

    def __init__(self, env: Any, probability: float, duration: int, seed: Seed = 0):
        super().__init__(env)
        if not 0.0 <= float(probability) <= 1.0:
            raise ConfigError(f"probability must be in [0, 1], got {probability!r}")
        check_int("duration", duration, low=1, unit=" env steps")
        self.probability, self.duration = float(probability), duration
        self._rng = np_random(seed)
        self._mode = env.unwrapped.cfg.action_mode
        if self._mode not in _STOP:
            raise ConfigError(
                f"DelayInjection cannot hold robots in action_mode {self._mode!r} (modes: "
                f"{', '.join(_STOP)}); use uncertainty=RandomDelay(...) there"
            )
        self._left: dict[str, int] = {}

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Reset the env; ``seed`` also re-seeds the delays (with a stream of its own)."""
        if seed is not None:
            self._rng = np_random(np.random.SeedSequence(seed).spawn(1)[0].generate_state(1)[0])
        self._left = dict.fromkeys(self.env.possible_agents, 0)
        return self.env.reset(seed=seed, options=options)

    def step(self, actions: dict[str, Any]) -> Any:
        """Replace the delayed robots' actions by stop, then step."""
        agents = list(self.env.agents)
        starts = self._rng.random(len(agents)) < self.probability
        delayed = {}
        for a, start in zip(agents, starts.tolist()):
            if start and self._left[a] == 0:
                self._left[a] = self.duration
            delayed[a] = self._left[a] > 0
            if delayed[a]:
                self._left[a] -= 1
        acts = {a: (_STOP[self._mode] if delayed.get(a) else act) for a, act in actions.items()}
        obs, rew, term, trunc, infos = self.env.step(acts)
        for a, info in infos.items():
            info["delayed"] = bool(delayed.get(a, False))
        return obs, rew, term, trunc, infos
