"""Download and unpack the official MovingAI MAPF benchmark archives (standard library only).

The archives ``mapf-map.zip``, ``mapf-scen-random.zip`` and ``mapf-scen-even.zip`` are
fetched from ``https://movingai.com/benchmarks/mapf/`` (override with the ``url`` argument or
the environment variable ``MAPF_GYM_DATA_URL``) and unpacked into the data folder of
:func:`mapf_gym.maps.benchmarks.data_dir`. Unpacking refuses entries that would land outside
the folder (zip slip). Fetching is idempotent: an archive already unpacked (recorded in a
small ``.mapf-gym-<archive>.json`` file next to the data) is skipped unless ``force``.
"""

from __future__ import annotations

import json
import os
import shutil
import urllib.error
import urllib.parse
import urllib.request
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path, PurePosixPath

from mapf_gym.errors import ConfigError, DataFormatError, DataNotFoundError
from mapf_gym.maps.benchmarks import data_dir as _data_dir

#: Where the MovingAI MAPF archives live.
DEFAULT_BASE_URL = "https://movingai.com/benchmarks/mapf/"
#: Environment variable overriding :data:`DEFAULT_BASE_URL`.
URL_ENV = "MAPF_GYM_DATA_URL"
#: The archives fetched by default: maps, random scenarios, even scenarios.
ARCHIVES: tuple[str, ...] = ("mapf-map.zip", "mapf-scen-random.zip", "mapf-scen-even.zip")
#: Refuse archives that would unpack to more than this many bytes.
MAX_UNPACKED_BYTES = 4 * 1024**3
_CHUNK = 1 << 16
_ZIP_ERRORS = (zipfile.BadZipFile, OSError, EOFError, ValueError, NotImplementedError)
_USER_AGENT = "mapf-gym (https://movingai.com benchmark fetcher)"


@dataclass(frozen=True)
class ArchiveResult:
    """What happened to one archive.

    Attributes:
        archive: file name, e.g. ``"mapf-map.zip"``.
        url: where it was (or would have been) downloaded from.
        status: ``"downloaded"`` or ``"present"`` (already unpacked earlier).
        files: number of files the archive unpacked into the data folder.
        bytes: size of the downloaded archive in bytes (0 when present).
    """

    archive: str
    url: str
    status: str
    files: int
    bytes: int


@dataclass(frozen=True)
class FetchReport:
    """The result of :func:`fetch_data`: the data folder and one entry per archive."""

    dest: Path
    archives: tuple[ArchiveResult, ...]

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready dictionary (snake_case keys)."""
        return {"dest": str(self.dest), "archives": [asdict(a) for a in self.archives]}


def base_url(url: str | None = None) -> str:
    """The base URL: the argument, else ``$MAPF_GYM_DATA_URL``, else the MovingAI site.

    Raises:
        ConfigError: if the URL is not ``http``, ``https`` or ``file``.
    """
    chosen = url or os.environ.get(URL_ENV, "").strip() or DEFAULT_BASE_URL
    scheme = urllib.parse.urlparse(chosen).scheme.lower()
    if scheme not in ("http", "https", "file"):
        raise ConfigError(f"data URL {chosen!r} must start with http://, https:// or file://")
    return chosen.rstrip("/") + "/"


def fetch_data(
    dest: str | os.PathLike[str] | None = None,
    url: str | None = None,
    *,
    archives: Sequence[str] = ARCHIVES,
    timeout: float = 60.0,
    force: bool = False,
    log: Callable[[str], None] | None = None,
) -> FetchReport:
    """Download and unpack the benchmark archives into ``dest`` (default: the data folder).

    Args:
        dest: target folder (created if needed); default :func:`~mapf_gym.maps.benchmarks.data_dir`.
        url: base URL (see :func:`base_url`).
        archives: archive file names to fetch.
        timeout: network timeout in seconds for connecting and for each read.
        force: download again even if an archive was unpacked before.
        log: called with one progress line per archive (e.g. ``print``).

    Raises:
        DataNotFoundError: on a network failure, naming the URL.
        DataFormatError: if a download is not a valid zip or has unsafe entries.
        ConfigError: on a bad URL, timeout, or an unwritable destination.
    """
    if not timeout > 0:
        raise ConfigError(f"timeout must be positive seconds, got {timeout}")
    root = _data_dir(dest)
    base = base_url(url)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the data folder {root}: {exc.strerror or exc}") from exc
    results = []
    for archive in archives:
        result = _fetch_one(root, base, archive, timeout, force)
        results.append(result)
        if log is not None:
            log(f"{result.archive}: {result.status} ({result.files} files) from {result.url}")
    return FetchReport(root, tuple(results))


def _marker(root: Path, archive: str) -> Path:
    return root / f".mapf-gym-{archive}.json"


def _already_present(root: Path, archive: str) -> list[str] | None:
    """The files recorded for an earlier unpack of ``archive``, if they all still exist."""
    try:
        record = json.loads(_marker(root, archive).read_text())
        files = [str(f) for f in record["files"]]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return files if all((root / f).is_file() for f in files) else None


def _fetch_one(root: Path, base: str, archive: str, timeout: float, force: bool) -> ArchiveResult:
    if "/" in archive or "\\" in archive or archive in ("", ".", ".."):
        raise ConfigError(f"archive name {archive!r} must be a plain file name")
    url = base + urllib.parse.quote(archive)
    present = None if force else _already_present(root, archive)
    if present is not None:
        return ArchiveResult(archive, url, "present", len(present), 0)
    part = root / f".{archive}.part"
    try:
        size = download(url, part, timeout)
        files = safe_extract(part, root, source=url)
    finally:
        part.unlink(missing_ok=True)
    record = {"url": url, "files": files}
    _marker(root, archive).write_text(json.dumps(record, indent=1) + "\n")
    return ArchiveResult(archive, url, "downloaded", len(files), size)


def download(url: str, target: Path, timeout: float) -> int:
    """Stream ``url`` into the file ``target``; returns the number of bytes.

    Raises:
        DataNotFoundError: on any network failure, naming the URL.
        ConfigError: if ``target`` cannot be written.
    """
    request = urllib.request.Request(url, headers={"User-Agent": _USER_AGENT})
    how = (
        "check the network, or download the archive yourself and unzip it into "
        f"{target.parent} (or set {URL_ENV} to a mirror)"
    )
    try:
        out = target.open("wb")
    except OSError as exc:
        raise ConfigError(f"cannot write {target}: {exc.strerror or exc}") from exc
    size = 0
    with out:
        try:
            with urllib.request.urlopen(request, timeout=timeout) as response:
                while chunk := response.read(_CHUNK):
                    out.write(chunk)
                    size += len(chunk)
        except urllib.error.HTTPError as exc:
            raise DataNotFoundError(
                f"cannot download {url}: HTTP {exc.code} {exc.reason}; {how}"
            ) from None
        except urllib.error.URLError as exc:
            raise DataNotFoundError(f"cannot download {url}: {exc.reason}; {how}") from None
        except TimeoutError:
            raise DataNotFoundError(
                f"cannot download {url}: timed out after {timeout:g} s; {how}"
            ) from None
        except OSError as exc:  # connection reset, short read, ...
            raise DataNotFoundError(f"cannot download {url}: {exc}; {how}") from None
    return size


def _member_path(root: Path, name: str, source: str) -> Path | None:
    """Safe target of a zip entry under ``root`` (``None`` for directories).

    Raises:
        DataFormatError: for absolute names, ``..`` parts, or targets outside ``root``.
    """
    clean = name.replace("\\", "/")
    pure = PurePosixPath(clean)
    if clean.startswith("/") or (pure.parts and ":" in pure.parts[0]):
        raise DataFormatError(f"archive entry {name!r} has an absolute path", source)
    if any(part == ".." for part in pure.parts):
        raise DataFormatError(f"archive entry {name!r} points outside the folder", source)
    if clean.endswith("/") or not pure.parts:
        return None
    target = (root / Path(*pure.parts)).resolve()
    if not target.is_relative_to(root.resolve()):
        raise DataFormatError(f"archive entry {name!r} points outside the folder", source)
    return target


def safe_extract(zip_path: Path, root: Path, source: str | None = None) -> list[str]:
    """Unpack a zip archive under ``root``, refusing entries that would escape it.

    Every entry is checked before any file is written. Symbolic links are refused.

    Args:
        zip_path: the archive.
        root: destination folder.
        source: name used in error messages (default: the archive path).

    Returns:
        The unpacked files, as POSIX paths relative to ``root``.

    Raises:
        DataFormatError: if the file is not a zip archive or an entry is unsafe.
    """
    where = source or str(zip_path)
    try:
        zf = zipfile.ZipFile(zip_path)
    except _ZIP_ERRORS as exc:
        raise DataFormatError(f"not a valid zip archive ({exc})", where) from None
    with zf:
        plan: list[tuple[zipfile.ZipInfo, Path]] = []
        total = 0
        for info in zf.infolist():
            if (info.external_attr >> 16) & 0o170000 == 0o120000:
                raise DataFormatError(f"archive entry {info.filename!r} is a symbolic link", where)
            target = _member_path(root, info.filename, where)
            if target is not None:
                plan.append((info, target))
                total += info.file_size
        if total > MAX_UNPACKED_BYTES:
            raise DataFormatError(f"archive would unpack to {total} bytes (too large)", where)
        files = []
        base = root.resolve()
        for info, target in plan:
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_name(target.name + ".part")
            try:
                with zf.open(info) as src, tmp.open("wb") as dst:
                    shutil.copyfileobj(src, dst, _CHUNK)
            except _ZIP_ERRORS as exc:
                tmp.unlink(missing_ok=True)
                raise DataFormatError(f"cannot unpack {info.filename!r}: {exc}", where) from None
            os.replace(tmp, target)
            files.append(target.relative_to(base).as_posix())
    return files
