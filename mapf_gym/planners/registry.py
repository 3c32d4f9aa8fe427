"""The planner registry: names (``pp``, ``pp-restarts``, ``pbs``, ``cbs``, ``lns``...) to planners.

>>> from mapf_gym.planners import available, get
>>> "pp" in available()
True
>>> get("pp", order="shortest").name
'pp'
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

from mapf_gym.errors import ConfigError

_REGISTRY: dict[str, Callable[..., Any]] = {}

T = TypeVar("T")


def register(name: str) -> Callable[[T], T]:
    """Class decorator: make ``get(name, **options)`` build ``cls(**options)``.

    Sets ``cls.name`` to ``name`` when the class has no name of its own. Registering a name
    twice replaces the earlier planner (so users can override built-ins deliberately).
    """
    if not isinstance(name, str) or not name:
        raise ConfigError(f"planner name must be a non-empty string, got {name!r}")

    def deco(cls: T) -> T:
        if not getattr(cls, "name", ""):
            cls.name = name  # type: ignore[attr-defined]
        _REGISTRY[name] = cls  # type: ignore[assignment]
        return cls

    return deco


def get(name: str, **options: Any) -> Any:
    """Build the planner registered as ``name`` with its options.

    Raises:
        ConfigError: for an unknown name (listing the known ones) or bad options.
    """
    factory = _REGISTRY.get(name)
    if factory is None:
        raise ConfigError(f"unknown planner {name!r}; available: {', '.join(available())}")
    try:
        planner = factory(**options)
    except TypeError as exc:
        raise ConfigError(f"bad options for planner {name!r}: {exc}") from exc
    if getattr(planner, "name", "") != name:
        planner.name = name
    return planner


def available() -> list[str]:
    """Registered planner names, sorted."""
    return sorted(_REGISTRY)
