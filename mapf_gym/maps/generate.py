"""Maps by benchmark name: which names can be generated, and generating them.

``generate_map("random-64-64-10", seed=0)`` parses the family and its parameters from the
name and calls that family's generator in :mod:`mapf_gym.maps.generators` (cells are 1 m).
"""

from __future__ import annotations

import re

import numpy as np

from mapf_gym.errors import ConfigError, DataNotFoundError
from mapf_gym.maps.generators import empty_map, maze_map, random_map, room_map, warehouse_map
from mapf_gym.maps.grid import GridMap
from mapf_gym.seeding import np_random

#: Map families :func:`generate_map` knows, with their name patterns.
FAMILY_PATTERNS: dict[str, str] = {
    "empty": "empty-W-H",
    "random": "random-W-H-PERCENT",
    "room": "room-W-H-ROOMSIZE",
    "maze": "maze-W-H-CORRIDOR",
    "warehouse": "warehouse-COLUMNS-ROWS-LENGTH-DEPTH-AISLE",
}
_PARAM_COUNTS = {"empty": 2, "random": 3, "room": 3, "maze": 3, "warehouse": 5}
_RANDOM_FAMILIES = frozenset({"random", "room", "maze"})


def parse_map_name(name: str) -> tuple[str, tuple[int, ...]]:
    """Split a generatable benchmark name into its family and integer parameters.

    >>> parse_map_name("warehouse-10-20-10-2-1")
    ('warehouse', (10, 20, 10, 2, 1))

    Raises:
        DataNotFoundError: if the name is not one of the generatable families (e.g.
            ``den312d``, a game map that only the benchmark data has).
        ConfigError: if the family is known but its parameters are malformed.
    """
    text = str(name).strip().removesuffix(".map")
    family, _, rest = text.partition("-")
    if family not in _PARAM_COUNTS:
        raise DataNotFoundError(
            f"map {text!r} cannot be generated (generatable families: "
            f"{', '.join(FAMILY_PATTERNS.values())}); get the MovingAI benchmark data with "
            "`mapf-gym data fetch`, or set MAPF_GYM_DATA to a folder that holds "
            f"{text}.map"
        )
    parts = rest.split("-") if rest else []
    if len(parts) != _PARAM_COUNTS[family] or not all(re.fullmatch(r"\d+", p) for p in parts):
        raise ConfigError(
            f"map name {text!r} does not match the pattern {FAMILY_PATTERNS[family]!r} "
            "(non-negative integers)"
        )
    return family, tuple(int(p) for p in parts)


def is_generatable(name: str) -> bool:
    """Whether :func:`generate_map` can build a map of this name."""
    try:
        parse_map_name(name)
    except (DataNotFoundError, ConfigError):
        return False
    return True


def needs_seed(name: str) -> bool:
    """Whether the family of ``name`` is random (random, room, maze), so needs a seed."""
    return parse_map_name(name)[0] in _RANDOM_FAMILIES


def generate_map(name: str, seed: int | np.random.Generator | None = None) -> GridMap:
    """Generate a map from its benchmark name (e.g. ``"random-64-64-10"``).

    Args:
        name: a name of one of the families in :data:`FAMILY_PATTERNS`.
        seed: integer seed or generator; required for the random, room and maze families,
            ignored by the deterministic empty and warehouse families.

    >>> generate_map("empty-32-32").num_free
    1024
    >>> generate_map("maze-32-32-4", seed=1) == generate_map("maze-32-32-4", seed=1)
    True

    Raises:
        DataNotFoundError: for names that cannot be generated (e.g. ``den312d``); the
            message tells how to get the data.
        ConfigError: for malformed parameters, or a random family without a seed.
    """
    family, params = parse_map_name(name)
    label = f"{family}-{'-'.join(str(p) for p in params)}"
    if family == "empty":
        return empty_map(*params, name=label)
    if family == "warehouse":
        return warehouse_map(*params, name=label)
    if seed is None:
        raise ConfigError(f"map family {family!r} is random: pass seed= to generate {label!r}")
    rng = np_random(seed)
    w, h, k = params
    if family == "random":
        return random_map(w, h, k, rng, name=label)
    if family == "room":
        return room_map(w, h, k, rng, name=label)
    return maze_map(w, h, k, rng, name=label)
