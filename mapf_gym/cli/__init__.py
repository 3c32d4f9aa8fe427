"""The ``mapf-gym`` command line.

Each subcommand lives in its own module ``mapf_gym.cli.<name>``, exposing
``register(subparsers)``, which adds an ``argparse`` sub-parser whose ``func`` default takes the
parsed arguments and returns the exit code. Shared conventions (``--json`` output, error
reporting without tracebacks) are in :mod:`mapf_gym.cli.common`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings
from collections.abc import Sequence

from mapf_gym.cli.common import report_error
from mapf_gym.errors import MAPFGymError

#: Subcommand modules, in the order ``mapf-gym --help`` lists them.
COMMANDS: tuple[str, ...] = ("validate", "data", "adg", "execute", "run", "plan")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="mapf-gym",
        description="Plan, validate and execute MAPF plans on simulated differential-drive robots.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"mapf_gym.cli.{name}").register(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Print a warning as one ``mapf-gym: warning: ...`` line on stderr (no source line)."""
    print(f"mapf-gym: warning: {message}", file=sys.stderr if file is None else file)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mapf-gym`` console script; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    previous = warnings.showwarning
    warnings.showwarning = _show_warning
    try:
        return int(args.func(args))
    except MAPFGymError as exc:
        return report_error(exc, getattr(args, "json", False))
    except KeyboardInterrupt:
        print("mapf-gym: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
