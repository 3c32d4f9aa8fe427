"""Find the MovingAI benchmark maps and scenarios on disk, or fall back to generated maps.

The data folder is, in order: the ``data_dir`` argument, the environment variable
``MAPF_GYM_DATA``, or the per-user cache ``$XDG_CACHE_HOME/mapf-gym`` (default
``~/.cache/mapf-gym``), where ``mapf-gym data fetch`` puts the official archives. Both the
layout ``maps/<name>.map`` + ``scens/<name>-random-<N>.scen`` and the layout of the unpacked
MovingAI archives (``mapf-map/<name>.map``, ``scen-random/...``, ``scen-even/...``) are
found; any other layout is searched for the file name, up to :data:`SEARCH_DEPTH` folders
deep.

When a benchmark map is missing, :func:`load_map` generates the map of the same family
(see :mod:`mapf_gym.maps.generate`) and warns with :class:`GeneratedMapWarning`;
:func:`locate_map` tells callers beforehand whether that will happen.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

from mapf_gym.errors import ConfigError, DataNotFoundError, MapFormatError, ScenarioFormatError
from mapf_gym.maps.generate import generate_map, is_generatable, needs_seed
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.movingai import ScenarioEntry, read_map, read_scen
from mapf_gym.textio import check_input_file

PathLike = str | os.PathLike[str]

#: The six benchmark maps mapf-gym uses, by canonical MovingAI name.
BENCHMARK_MAPS: tuple[str, ...] = (
    "empty-32-32",
    "random-64-64-10",
    "room-64-64-16",
    "den312d",
    "maze-32-32-4",
    "warehouse-10-20-10-2-1",
)
#: Short aliases of the benchmark maps.
ALIASES: dict[str, str] = {
    "empty": "empty-32-32",
    "random": "random-64-64-10",
    "room": "room-64-64-16",
    "den312d": "den312d",
    "maze": "maze-32-32-4",
    "warehouse": "warehouse-10-20-10-2-1",
}
#: Environment variable naming the data folder.
DATA_ENV = "MAPF_GYM_DATA"
#: How many folders deep the data folder is searched for a file of another layout.
SEARCH_DEPTH = 4
#: Seed used for generated fallback maps unless the caller passes another.
FALLBACK_SEED = 0

_MAP_DIRS = ("maps", "mapf-map", "map", ".")
_SCEN_DIRS = {
    "random": ("scens", "scen-random", "mapf-scen-random/scen-random", "scen", "."),
    "even": ("scens", "scen-even", "mapf-scen-even/scen-even", "scen", "."),
}
_SCEN_SHORT = re.compile(r"(random|even)-(\d+)")
HOW_TO_GET = (
    "run `mapf-gym data fetch` to download the MovingAI benchmark, or set "
    f"{DATA_ENV} to a folder that holds it"
)


class GeneratedMapWarning(UserWarning):
    """A benchmark map or scenario was not on disk, so a generated substitute is used."""


@dataclass(frozen=True)
class MapSource:
    """Where a map comes from.

    Attributes:
        name: the map's canonical name (file name without ``.map``).
        path: the ``.map`` file, or ``None`` when the map will be generated.
        generated: True when the map is not on disk and will be generated.
    """

    name: str
    path: Path | None
    generated: bool


def canonical_name(name: str) -> str:
    """The canonical map name of an alias (``"warehouse"`` -> ``"warehouse-10-20-10-2-1"``).

    Other names are returned unchanged (without a ``.map`` suffix).

    >>> canonical_name("room")
    'room-64-64-16'
    """
    text = str(name).strip().removesuffix(".map")
    return ALIASES.get(text.lower(), text)


def data_dir(data_dir: PathLike | None = None) -> Path:
    """The benchmark data folder: the argument, else ``$MAPF_GYM_DATA``, else the user cache.

    The folder need not exist.
    """
    if data_dir is not None:
        return Path(data_dir).expanduser()
    env = os.environ.get(DATA_ENV, "").strip()
    if env:
        return Path(env).expanduser()
    cache = os.environ.get("XDG_CACHE_HOME", "").strip()
    base = Path(cache).expanduser() if cache else Path.home() / ".cache"
    return base / "mapf-gym"


_root = data_dir  # reachable inside functions whose ``data_dir`` parameter shadows it


def _find_file(root: Path, file_name: str, subdirs: tuple[str, ...]) -> Path | None:
    """``root/<subdir>/<file_name>`` for the first subdir that has it, else a recursive hit."""
    if not root.is_dir():
        return None
    for sub in subdirs:
        candidate = root / sub / file_name
        if candidate.is_file():
            return candidate
    hits = sorted(p for p in _walk(root) if p.name == file_name)
    return hits[0] if hits else None


def _walk(root: Path, max_depth: int = SEARCH_DEPTH) -> list[Path]:
    """Files under ``root`` at most ``max_depth`` folders deep (hidden folders skipped)."""
    out = []
    base = len(root.parts)
    for folder, dirs, files in os.walk(root):
        depth = len(Path(folder).parts) - base
        dirs[:] = [] if depth >= max_depth else sorted(d for d in dirs if not d.startswith("."))
        out.extend(Path(folder) / f for f in files)
    return out


def list_scens(map_name: str, kind: str, data_dir: PathLike | None = None) -> list[Path]:
    """The ``<map>-<kind>-<N>.scen`` files in the data folder, sorted by ``N``.

    Args:
        map_name: benchmark name or alias.
        kind: ``"random"`` or ``"even"``.
        data_dir: the data folder (see :func:`data_dir`).
    """
    name = canonical_name(map_name)
    pattern = re.compile(rf"{re.escape(name)}-{re.escape(kind)}-(\d+)\.scen")
    root = _root(data_dir)
    found: dict[int, Path] = {}
    if root.is_dir():
        for p in sorted(_walk(root)):
            m = pattern.fullmatch(p.name)
            if m:
                found.setdefault(int(m.group(1)), p)
    return [found[k] for k in sorted(found)]


def _present(path: Path) -> bool:
    """Whether to hand ``path`` to the reader: a file, or something that is not one.

    A FIFO, a device or a symlink loop goes to the reader too, so that its error says what
    the path is instead of "missing".
    """
    return path.is_file() or (os.path.lexists(path) and not path.is_dir())


def looks_like_path(text: str) -> bool:
    """Whether ``text`` is meant as a file path (a folder separator or a map/scen suffix)."""
    return os.sep in text or "/" in text or text.endswith((".map", ".scen"))


def locate_map(
    name_or_path: PathLike, data_dir: PathLike | None = None, *, allow_generated: bool = True
) -> MapSource:
    """Find a map file, or decide to generate it.

    Args:
        name_or_path: a ``.map`` file, or a benchmark name or alias (``"warehouse"``). A
            text with a folder separator or a ``.map`` suffix is a path. A bare word is a
            benchmark name first; if it is none (not on disk, not generatable) but names an
            existing file, that file is the map, whatever its suffix (it is read as a
            MovingAI map, and format errors say so).
        data_dir: the data folder (see :func:`data_dir`).
        allow_generated: allow a generated substitute when the file is missing.

    Raises:
        DataNotFoundError: if a given path does not exist, or the map is not on disk and
            cannot (or may not) be generated; the message tells how to get the data.
        MapFormatError: if the given path is a directory.
    """
    text = os.fspath(name_or_path)
    path = Path(text).expanduser()
    if looks_like_path(text):
        if _present(path):
            return MapSource(path.name.removesuffix(".map"), path, False)
        _reject_directory(path, MapFormatError, ".map")
        if not (path.parent == Path(".") and text.endswith(".map")):
            raise DataNotFoundError(f"map file {text!r} does not exist (or is not a file)")
    name = canonical_name(text)
    root = _root(data_dir)
    found = _find_file(root, f"{name}.map", _MAP_DIRS)
    if found is not None:
        return MapSource(name, found, False)
    if allow_generated and is_generatable(name):
        return MapSource(name, None, True)
    if _present(path):  # not a benchmark name but an existing file: the user means that file
        return MapSource(path.name.removesuffix(".map"), path, False)
    _reject_directory(path, MapFormatError, ".map")
    why = "cannot be generated" if not is_generatable(name) else "generation is disabled"
    raise DataNotFoundError(f"map {name!r} is not in {root} and {why}; {HOW_TO_GET}")


def _reject_directory(
    path: Path, error: type[MapFormatError] | type[ScenarioFormatError], suffix: str
) -> None:
    """Raise ``error`` naming ``path`` if it is a directory."""
    if path.is_dir():
        raise error(f"is a directory, not a {suffix} file", path)


def read_map_file(path: Path) -> GridMap:
    """:func:`read_map`; a format error in a file not named ``*.map`` says it was read as one."""
    check_input_file(path, MapFormatError)  # not a regular file: no hint about its content
    try:
        return read_map(path)
    except MapFormatError as exc:
        if path.suffix == ".map":
            raise
        raise MapFormatError(
            f"{exc.reason} (the file exists but is not a .map file; it was read as a MovingAI map)",
            exc.path,
            exc.line,
        ) from exc


def read_scen_file(path: Path) -> list[ScenarioEntry]:
    """:func:`read_scen`, with the same hint as :func:`read_map_file` for other suffixes."""
    check_input_file(path, ScenarioFormatError)
    try:
        return read_scen(path)
    except ScenarioFormatError as exc:
        if path.suffix == ".scen":
            raise
        raise ScenarioFormatError(
            f"{exc.reason} (the file exists but is not a .scen file; it was read as a MovingAI "
            "scenario)",
            exc.path,
            exc.line,
        ) from exc


def load_map(
    name_or_path: PathLike,
    data_dir: PathLike | None = None,
    *,
    allow_generated: bool = True,
    seed: int = FALLBACK_SEED,
) -> GridMap:
    """Load a map file or benchmark map, generating a substitute when the data is missing.

    Args:
        name_or_path: a ``.map`` file, or a benchmark name or alias.
        data_dir: the data folder (see :func:`data_dir`).
        allow_generated: if False, a missing map raises instead of being generated.
        seed: seed of a generated random/room/maze substitute.

    Warns:
        GeneratedMapWarning: when the map is generated (its ``name`` is still the
            benchmark name; use :func:`locate_map` to know in advance).

    Raises:
        DataNotFoundError: see :func:`locate_map`.
        MapFormatError: if the file is malformed.
    """
    source = locate_map(name_or_path, data_dir, allow_generated=allow_generated)
    if source.path is not None:
        return read_map_file(source.path)
    return generated_map(source.name, _root(data_dir), seed, stacklevel=3)


def generated_map(name: str, root: Path, seed: int, stacklevel: int) -> GridMap:
    """The generated substitute of benchmark map ``name``, warning that ``root`` lacks it."""
    seeded = f" with seed {seed}" if needs_seed(name) else ""
    warnings.warn(
        f"benchmark map {name!r} not found in {root}; using a generated map of the "
        f"same family{seeded} ({HOW_TO_GET})",
        GeneratedMapWarning,
        stacklevel=stacklevel,
    )
    return generate_map(name, seed=seed)


def _parse_scen_short(scen: str) -> tuple[str, int]:
    m = _SCEN_SHORT.fullmatch(scen.strip().lower())
    if m is None:
        raise ConfigError(
            f"scenario {scen!r} is neither an existing file nor a short name like 'random-1' "
            "or 'even-3'"
        )
    return m.group(1), int(m.group(2))


def find_scen(map_name: str, scen: PathLike = "random-1", data_dir: PathLike | None = None) -> Path:
    """Find a scenario file: ``scen`` is a path, or a short name (``random-1``, ``even-3``).

    A bare file name (``warehouse-10-20-10-2-1-even-3.scen``) that is not in the current
    folder is looked up in the data folder. A short name is always a short name; any other
    existing file is the scenario, whatever its suffix.

    Raises:
        DataNotFoundError: if the file does not exist; the message tells how to get it.
        ScenarioFormatError: if ``scen`` is a directory.
        ConfigError: if ``scen`` is neither a file nor a short name.
    """
    return find_scen_near(map_name, os.fspath(scen), _root(data_dir), ())


def find_scen_near(map_name: str, text: str, root: Path, near: tuple[Path, ...]) -> Path:
    """:func:`find_scen`, also trying the scenario folders next to the ``near`` folders."""
    path = Path(text).expanduser()
    if looks_like_path(text) and _present(path):
        return path
    if looks_like_path(text):
        _reject_directory(path, ScenarioFormatError, ".scen")
        if not (path.parent == Path(".") and text.endswith(".scen")):
            raise DataNotFoundError(f"scenario file {text!r} does not exist (or is not a file)")
        file_name, subdirs = text, _SCEN_DIRS["random"] + _SCEN_DIRS["even"]
    elif _SCEN_SHORT.fullmatch(text.strip().lower()) is None and (path.exists() or _present(path)):
        _reject_directory(path, ScenarioFormatError, ".scen")
        return path  # not a short name but an existing file: the user means that file
    else:
        kind, number = _parse_scen_short(text)
        file_name = f"{canonical_name(map_name)}-{kind}-{number}.scen"
        subdirs = _SCEN_DIRS[kind]
    found = _find_file(root, file_name, subdirs)
    for folder in near:
        for sub in subdirs:
            if found is None and (folder / sub / file_name).is_file():
                found = folder / sub / file_name
    if found is None:
        raise DataNotFoundError(f"scenario {file_name} is not in {root}; {HOW_TO_GET}")
    return found
