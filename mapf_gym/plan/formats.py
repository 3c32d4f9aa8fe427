"""Plan-file format names and coordinate orders, shared by the plan reader and writer."""

from __future__ import annotations

import os

from mapf_gym.errors import ConfigError

PathLike = str | os.PathLike[str]

#: Plan file formats understood by :func:`~mapf_gym.plan.io.parse_plan` and
#: :func:`~mapf_gym.plan.io_write.format_plan`.
FORMATS = ("timed", "untimed", "lacam", "json")
#: Coordinate order each format uses when ``order`` is not given.
DEFAULT_ORDER = {"timed": "xy", "untimed": "yx", "lacam": "xy", "json": "xy"}
#: The two cell coordinate orders of the text formats.
ORDERS = ("xy", "yx")


def check_choice(name: str, value: str | None, choices: tuple[str, ...]) -> None:
    """Raise :class:`~mapf_gym.errors.ConfigError` unless ``value`` is ``None`` or a choice."""
    if value is not None and value not in choices:
        raise ConfigError(f"{name} must be one of {choices}, got {value!r}")
