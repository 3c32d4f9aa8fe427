"""Action spaces, action conversion and render-mode support shared by both env views."""

from __future__ import annotations

import importlib.util
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

from mapf_gym.envs.config import BASE_RENDER_MODES
from mapf_gym.errors import ConfigError

#: The action modes with ``Discrete(2)`` actions per robot (hold: 1 = hold; order: 1 = claim).
DISCRETE_MODES = ("hold", "order")


def render_modes() -> list[str]:
    """``rgb_array``, ``ansi``, and ``human`` when pygame is installed."""
    human = importlib.util.find_spec("pygame") is not None
    return [*BASE_RENDER_MODES, *(["human"] if human else [])]


def check_render_mode(mode: str | None, modes: Sequence[str]) -> str | None:
    """``mode`` if supported (``human`` always is: without pygame it fails when drawn)."""
    if mode is None or mode in modes or mode == "human":
        return mode
    raise ConfigError(f"render_mode must be None or one of {list(modes)}, got {mode!r}")


def agent_action_space(mode: str) -> spaces.Space:
    """One robot's action space: Discrete(2), Box([0, 1]) or Box([-1, 1]^2)."""
    if mode in DISCRETE_MODES:
        return spaces.Discrete(2)
    if mode == "speed":
        return spaces.Box(0.0, 1.0, shape=(1,), dtype=np.float32)
    return spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


def joint_action_space(mode: str, n: int) -> spaces.Space:
    """All robots' action space: MultiDiscrete([2] * N), Box([0, 1]^N) or Box([-1, 1]^(N, 2))."""
    if mode in DISCRETE_MODES:
        return spaces.MultiDiscrete(np.full(n, 2, dtype=np.int64))
    if mode == "speed":
        return spaces.Box(0.0, 1.0, shape=(n,), dtype=np.float32)
    return spaces.Box(-1.0, 1.0, shape=(n, 2), dtype=np.float32)


def to_array(mode: str, actions: Any, n: int) -> np.ndarray:
    """Actions of the N robots (a sequence or array) as the core's checked array.

    Returns hold and order ``[N]`` bool, speed ``[N]`` float64 in [0, 1], velocity ``[N, 2]``
    float64 in [-1, 1].

    Raises:
        ConfigError: on a wrong shape, a value outside the space, or a ``nan``.
    """
    arr = np.asarray(actions)
    if mode in DISCRETE_MODES:
        arr = arr.reshape(-1) if arr.size == n else arr
        if (
            arr.shape != (n,)
            or arr.dtype.kind not in "biu"
            or (n and not 0 <= arr.min() <= arr.max() <= 1)
        ):
            raise ConfigError(f"{mode} actions must be {n} values in {{0, 1}}, got {actions!r}")
        return arr.astype(bool)
    shape = (n,) if mode == "speed" else (n, 2)
    try:
        arr = np.asarray(arr, dtype=np.float64).reshape(shape)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{mode} actions must have shape {shape}: {exc}") from exc
    if np.isnan(arr).any():
        raise ConfigError(f"{mode} actions must not contain nan")
    low = 0.0 if mode == "speed" else -1.0
    return np.clip(arr, low, 1.0)


def gather(actions: Mapping[str, Any], agents: Sequence[str], live: Sequence[str], mode: str):
    """The actions dict of the live agents as a list over all agents (idle for the others)."""
    missing = [a for a in live if a not in actions]
    if missing:
        raise ConfigError(f"no action for agent(s) {missing[:5]} (every live agent must act)")
    idle = {"hold": 0, "speed": 1.0, "velocity": (0.0, 0.0), "order": 0}[mode]
    if len(live) == len(agents):
        if mode in DISCRETE_MODES:
            try:
                return np.fromiter(map(actions.__getitem__, agents), np.int64, len(agents))
            except (TypeError, ValueError):
                pass  # not plain integers: let to_array report it
        return [actions[a] for a in agents]
    alive = set(live)
    return [actions[a] if a in alive else idle for a in agents]
