"""Replay recording: each episode written as an offline HTML replay or a GIF."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo.utils.wrappers import BaseParallelWrapper

from mapf_gym.errors import ConfigError
from mapf_gym.numbers import check_int


class RecordReplay(BaseParallelWrapper):
    """Records the robots' poses every env step and saves each episode at its end.

    Files are ``<folder>/<prefix>-<episode>.html`` (:func:`mapf_gym.render.save_html`) or
    ``.gif`` (:func:`mapf_gym.render.save_gif`); :attr:`paths` lists those written.

    Args:
        env: a :class:`~mapf_gym.envs.MAPFExecParallelEnv` (or a wrapper of it).
        folder: where to write (created if needed).
        fmt: ``"html"`` or ``"gif"``.
        prefix: file name prefix.
        every: record every ``every``-th episode (1 = all).

    >>> import tempfile
    >>> from mapf_gym.envs import ADGPolicy, MAPFExecParallelEnv
    >>> folder = tempfile.mkdtemp()
    >>> env = RecordReplay(MAPFExecParallelEnv(map="empty", num_robots=2), folder)
    >>> obs, _ = env.reset(seed=0)
    >>> policy = ADGPolicy(env)
    >>> while env.agents:
    ...     obs, *_ = env.step(policy(obs))
    >>> [p.name for p in env.paths]
    ['replay-0.html']
    """

    def __init__(
        self, env: Any, folder: str | os.PathLike, fmt: str = "html", prefix: str = "replay",
        every: int = 1,
    ):  # fmt: skip
        super().__init__(env)
        if fmt not in ("html", "gif"):
            raise ConfigError(f"fmt must be 'html' or 'gif', got {fmt!r}")
        check_int("every", every, low=1)
        self.folder, self.fmt, self.prefix, self.every = Path(folder), fmt, prefix, every
        self.paths: list[Path] = []
        self._episode = -1
        self._samples: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        """Reset and start recording the new episode."""
        out = self.env.reset(seed=seed, options=options)
        self._episode += 1
        self._samples = []
        self._sample()
        return out

    def step(self, actions: dict[str, Any]) -> Any:
        """Step, record, and save once the episode ended."""
        out = self.env.step(actions)
        self._sample()
        if not self.env.agents and self._recording:
            self.paths.append(self._save())
        return out

    @property
    def _recording(self) -> bool:
        return self._episode % self.every == 0

    def _sample(self) -> None:
        if self._recording:
            ex = self.env.unwrapped.executor
            w = ex.world
            self._samples.append((ex.time, w.positions.copy(), w.angles.copy(), ex.finished))

    def _save(self) -> Path:
        from mapf_gym.render import save_gif, save_html
        from mapf_gym.sim.trajectory import Trajectory

        core = self.env.unwrapped.core
        s = self._samples
        traj = Trajectory(
            np.array([x[0] for x in s]), np.stack([x[1] for x in s]), np.stack([x[2] for x in s]),
            core.robot.radius, np.asarray(core.instance.goals, dtype=np.int64),
            np.stack([x[3] for x in s]),
        )  # fmt: skip
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / f"{self.prefix}-{self._episode}.{self.fmt}"
        save = save_html if self.fmt == "html" else save_gif
        return Path(save(traj, core.grid, path))
