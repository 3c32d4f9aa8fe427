"""Read a text file for a parser, turning I/O and encoding failures into format errors.

Bottom layer (imports only :mod:`mapf_gym.errors`): the map, scenario and plan readers share
it, so every one of them reports an unreadable or non-UTF-8 file the same way.
"""

from __future__ import annotations

import os
from pathlib import Path

from mapf_gym.errors import DataFormatError

PathLike = str | os.PathLike[str]


def read_text(path: PathLike, error: type[DataFormatError] = DataFormatError) -> str:
    """The content of a UTF-8 text file.

    Args:
        path: the file.
        error: the :class:`DataFormatError` subclass to raise (e.g. ``MapFormatError``).

    Raises:
        DataFormatError: (of class ``error``) naming the file, when it cannot be read (missing,
            a directory, no permission) or is not UTF-8 text (naming the first bad byte).

    >>> from mapf_gym.errors import PlanFormatError
    >>> try:
    ...     read_text("/nonexistent/plan.txt", PlanFormatError)
    ... except PlanFormatError as exc:
    ...     print(exc.path, "->", exc.reason)
    /nonexistent/plan.txt -> cannot read file: No such file or directory
    """
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise error(f"cannot read file: {exc.strerror or exc}", path) from exc
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"not UTF-8 text (byte {exc.start})", path) from exc
