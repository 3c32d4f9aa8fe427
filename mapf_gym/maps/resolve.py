"""Build the instance a command line asks for: a map and a scenario, with fallbacks.

:func:`resolve_instance` finds both files through :mod:`mapf_gym.maps.benchmarks`; when the
benchmark data is missing it generates the map and, for a short scenario name, draws a
seeded random instance instead (with a :class:`~mapf_gym.maps.benchmarks.GeneratedMapWarning`).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from mapf_gym.errors import ConfigError, DataNotFoundError
from mapf_gym.maps.benchmarks import (
    FALLBACK_SEED,
    HOW_TO_GET,
    GeneratedMapWarning,
    PathLike,
    find_scen_near,
    generated_map,
    locate_map,
    looks_like_path,
    read_map_file,
    read_scen_file,
)
from mapf_gym.maps.benchmarks import data_dir as data_root
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance, random_instance
from mapf_gym.maps.movingai import instance_from_entries


def resolve_instance(
    map: PathLike,
    scen: PathLike | None = None,
    agents: int | None = None,
    data_dir: PathLike | None = None,
    seed: int | None = None,
    *,
    allow_random: bool = True,
) -> Instance:
    """Build the instance the CLI asks for.

    Args:
        map: a ``.map`` file, or a benchmark name or alias.
        scen: a ``.scen`` file, or a short name (``random-1``, ``even-3``); ``None`` means
            ``random-1``. Short names are looked up in the data folder, then next to a
            given map file (its folder and that folder's parent, in the layouts above).
        agents: use the first ``agents`` entries of the scenario (all if ``None``).
        data_dir: the data folder (see :func:`data_dir`).
        seed: seed of generated substitutes (map and random instance); ``None`` means
            :data:`FALLBACK_SEED`, so runs stay reproducible.
        allow_random: if False, a missing scenario raises :class:`DataNotFoundError` instead
            of being replaced by a random instance (for plans, which solve one instance).

    A scenario written for another map name is used, with a ``UserWarning``.

    When the map is generated (no data on disk) and the scenario, given by short name, is
    not on disk either, a random instance of ``agents`` robots is drawn from ``seed``
    instead, with a :class:`GeneratedMapWarning` (unless ``allow_random`` is False).

    Raises:
        DataNotFoundError: if a needed file is missing and no substitute applies.
        MapFormatError, ScenarioFormatError: for malformed files (naming file and line) or a
            scenario that does not fit its map or has fewer than ``agents`` entries.
        ConfigError: for a negative ``agents``, or a random instance without ``agents``.
    """
    if agents is not None and (int(agents) != agents or agents < 0):
        raise ConfigError(f"agents must be a non-negative integer, got {agents!r}")
    seed = FALLBACK_SEED if seed is None else int(seed)
    source = locate_map(map, data_dir)
    if source.path is None:
        grid = generated_map(source.name, data_root(data_dir), seed, stacklevel=3)
        near: tuple[Path, ...] = ()
    else:
        grid = read_map_file(source.path)
        near = (source.path.parent, source.path.parent.parent)
    scen_text = "random-1" if scen is None else os.fspath(scen)
    try:
        scen_path = find_scen_near(source.name, scen_text, data_root(data_dir), near)
    except DataNotFoundError as exc:
        if not source.generated or looks_like_path(scen_text):
            raise
        if not allow_random:
            raise DataNotFoundError(
                f"benchmark map {source.name!r} and its scenario {scen_text!r} are not in "
                f"{data_root(data_dir)} (a random instance is not a substitute here); {HOW_TO_GET}"
            ) from exc
        return _random_fallback(grid, scen_text, agents, seed)
    entries = read_scen_file(scen_path)
    k = len(entries) if agents is None else int(agents)
    others = sorted({Path(e.map_file).name.removesuffix(".map") for e in entries[:k]} - {grid.name})
    if others:
        warnings.warn(
            f"{scen_path}: scenario is for map {others[0]!r}, used on map {grid.name!r}",
            UserWarning,
            stacklevel=2,
        )
    label = f"{scen_path.name.removesuffix('.scen')}:{k}"
    return instance_from_entries(grid, entries, k, path=scen_path, name=label)


def _random_fallback(grid: GridMap, scen: str, agents: int | None, seed: int) -> Instance:
    if agents is None:
        raise ConfigError(
            f"scenario {scen!r} of generated map {grid.name!r} is not on disk, so a random "
            "instance is drawn instead: pass the number of agents"
        )
    warnings.warn(
        f"scenario {grid.name}-{scen} not found; drawing a random instance of {agents} "
        f"agents on the generated map with seed {seed} ({HOW_TO_GET})",
        GeneratedMapWarning,
        stacklevel=3,
    )
    inst = random_instance(grid, int(agents), np.random.default_rng(seed))
    return Instance(grid, inst.starts, inst.goals, name=f"{grid.name}-generated-{seed}:{agents}")
