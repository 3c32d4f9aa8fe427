"""One check per kind of numeric parameter, for validating options (a bottom-layer leaf).

>>> [is_finite_number(v) for v in (0.5, 3, True, float("inf"), "1")]
[True, True, False, False, False]
>>> check_non_negative("rate", 0.25), check_int("steps", 3, low=1)
(0.25, 3)
>>> check_int("steps", 0, low=1)
Traceback (most recent call last):
    ...
mapf_gym.errors.ConfigError: steps must be an int >= 1, got 0
"""

from __future__ import annotations

import math
from numbers import Integral, Real

from mapf_gym.errors import ConfigError


def is_finite_number(value: object) -> bool:
    """Whether ``value`` is an ``int`` or ``float`` (not a ``bool``) and finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return math.isfinite(value)


def check_non_negative(name: str, value: object, *, finite: bool = True) -> float:
    """``value`` as a float if it is a real number >= 0 (finite unless ``finite=False``).

    Raises:
        ConfigError: naming ``name`` and the value otherwise (``bool`` is not a number here).
    """
    ok = isinstance(value, Real) and not isinstance(value, bool) and value >= 0
    if not ok or (finite and not math.isfinite(value)):
        raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}")
    return float(value)


def check_int(name: str, value: object, *, low: int = 0, unit: str = "") -> int:
    """``value`` as an int if it is an integer (numpy's too, not ``bool``) >= ``low``.

    Args:
        name: what the value is, for the message.
        value: the value to check.
        low: the least value allowed.
        unit: appended to the bound in the message (e.g. ``" env steps"``).

    Raises:
        ConfigError: naming ``name`` and the value otherwise.
    """
    if isinstance(value, bool) or not isinstance(value, Integral) or value < low:
        raise ConfigError(f"{name} must be an int >= {low}{unit}, got {value!r}")
    return int(value)
