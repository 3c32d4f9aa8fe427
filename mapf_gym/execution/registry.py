"""The executor registry: executors chosen by name, like the planners.

Every executor implements :class:`~mapf_gym.execution.protocol.Executor` and is built by a
factory with the signature of :class:`~mapf_gym.execution.ADGExecutor`'s constructor
(``world, adg, controller, uncertainty, rng, **options``). Registered here:

* ``adg``: :class:`~mapf_gym.execution.ADGExecutor`, the plan's passing orders, always.
* ``btpg``: :class:`~mapf_gym.execution.passing.BTPGExecutor`, bidirectional pairs taken
  first come, first served (Su, Veerapaneni and Li, AAAI 2024).
* ``stpg``: :class:`~mapf_gym.execution.passing.STPGExecutor`, passing orders re-optimised
  online when delays are observed (switchable TPG, after Berndt et al. 2023).
* ``claim``: :class:`~mapf_gym.execution.claims.ClaimExecutor`, ``btpg`` whose undecided
  passes a policy may claim (the environments' ``order`` action mode).

>>> from mapf_gym.execution.registry import available_executors
>>> available_executors()
['adg', 'btpg', 'claim', 'stpg']
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

from mapf_gym.errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.execution.protocol import Executor

F = TypeVar("F", bound=Callable[..., Any])
_REGISTRY: dict[str, Callable[..., Executor]] = {}
#: The built-in executors, by name: (module, class), imported when first asked for, so
#: that executor modules never import the registry (no import circle).
_BUILTIN = {
    "adg": ("mapf_gym.execution.executor", "ADGExecutor"),
    "btpg": ("mapf_gym.execution.passing", "BTPGExecutor"),
    "stpg": ("mapf_gym.execution.passing", "STPGExecutor"),
    "claim": ("mapf_gym.execution.claims", "ClaimExecutor"),
}


def register_executor(name: str) -> Callable[[F], F]:
    """Class decorator: make an executor available as ``name``.

    Raises:
        ConfigError: if the name is taken.
    """

    def deco(factory: F) -> F:
        _load_builtin()
        if name in _REGISTRY and _REGISTRY[name] is not factory:
            raise ConfigError(f"executor {name!r} is registered already")
        _REGISTRY[name] = factory
        return factory

    return deco


def _load_builtin() -> None:
    """Add the built-in executors to the registry (importing their modules once)."""
    for name, (module, cls) in _BUILTIN.items():
        if name not in _REGISTRY:
            _REGISTRY[name] = getattr(importlib.import_module(module), cls)


def get_executor(name: str) -> Callable[..., Executor]:
    """The factory registered as ``name``.

    Raises:
        ConfigError: for an unknown name (listing the known ones).
    """
    _load_builtin()
    if name not in _REGISTRY:
        raise ConfigError(f"unknown executor {name!r}; available: {', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def available_executors() -> list[str]:
    """Names of the registered executors, sorted."""
    _load_builtin()
    return sorted(_REGISTRY)
