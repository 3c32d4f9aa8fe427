"""Helpers shared by the CLI subcommands: JSON output, errors, common arguments."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from mapf_gym.errors import DataFormatError, InvalidPlanError, MAPFGymError

#: Exit codes: 0 success, 1 an invalid plan or a failed run, 2 bad input (file, format, args).
EXIT_OK, EXIT_INVALID, EXIT_BAD_INPUT = 0, 1, 2


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    """Add ``--json``: print one JSON object on stdout instead of text."""
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays and non-finite floats into plain JSON values."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def emit(args: argparse.Namespace, result: Mapping[str, Any], text: str) -> None:
    """Print ``result`` as one JSON object when ``--json`` was given, else ``text``."""
    if getattr(args, "json", False):
        print(json.dumps(to_jsonable(result)))
    else:
        print(text)


def report_error(exc: MAPFGymError, as_json: bool) -> int:
    """Print an error without a traceback and return its exit code."""
    code = EXIT_INVALID if isinstance(exc, InvalidPlanError) else EXIT_BAD_INPUT
    if as_json:
        payload: dict[str, Any] = {"error": type(exc).__name__, "message": str(exc)}
        if isinstance(exc, DataFormatError):
            payload.update(file=exc.path, line=exc.line)
        if isinstance(exc, InvalidPlanError):
            payload["errors"] = exc.errors
        print(json.dumps(payload))
    print(f"mapf-gym: error: {exc}", file=sys.stderr)
    return code
