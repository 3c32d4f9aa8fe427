"""``mapf-gym data``: fetch the MovingAI benchmark, list the benchmark maps, show the folder.

* ``mapf-gym data fetch [--url BASE] [--dest DIR] [--force] [--timeout S] [--json]``
* ``mapf-gym data list [--data-dir DIR] [--json]``
* ``mapf-gym data path [--data-dir DIR] [--json]``

Exit code 0 on success, 2 for bad input (a failed download, a bad option).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from mapf_gym.cli.common import EXIT_OK, add_json_flag, emit, positive_float
from mapf_gym.cli.output import say
from mapf_gym.errors import DataNotFoundError
from mapf_gym.maps.benchmarks import (
    ALIASES,
    BENCHMARK_MAPS,
    DATA_ENV,
    data_dir,
    list_scens,
    locate_map,
)
from mapf_gym.maps.fetch import URL_ENV, fetch_data
from mapf_gym.maps.generate import is_generatable


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``data`` subcommand and its ``fetch``/``list``/``path`` actions."""
    parser = subparsers.add_parser(
        "data",
        help="download / list the MovingAI benchmark data",
        description=f"Manage the MovingAI benchmark data folder (${DATA_ENV} or the user "
        "cache). Exit code 0 = success, 2 = bad input (failed download, bad option).",
    )
    actions = parser.add_subparsers(dest="data_command", metavar="ACTION")
    actions.required = True

    fetch = actions.add_parser("fetch", help="download and unpack the official archives")
    fetch.add_argument("--url", help=f"base URL of the archives (default ${URL_ENV} or MovingAI)")
    fetch.add_argument("--dest", type=Path, help="target folder (default: the data folder)")
    fetch.add_argument("--force", action="store_true", help="download again even if present")
    fetch.add_argument(
        "--timeout", type=positive_float, default=60.0, help="network timeout, seconds (> 0)"
    )
    add_json_flag(fetch)
    fetch.set_defaults(func=_fetch)

    listing = actions.add_parser("list", help="show the benchmark maps and where they come from")
    listing.add_argument("--data-dir", type=Path, help="data folder (default: see `data path`)")
    add_json_flag(listing)
    listing.set_defaults(func=_list)

    path = actions.add_parser("path", help="print the data folder")
    path.add_argument("--data-dir", type=Path, help="data folder to report")
    add_json_flag(path)
    path.set_defaults(func=_path)


def _fetch(args: argparse.Namespace) -> int:
    log = None if args.json else say
    report = fetch_data(args.dest, args.url, timeout=args.timeout, force=args.force, log=log)
    files = sum(a.files for a in report.archives)
    emit(args, report.to_dict(), f"benchmark data in {report.dest} ({files} files)")
    return EXIT_OK


def _list(args: argparse.Namespace) -> int:
    root = data_dir(args.data_dir)
    aliases = {v: k for k, v in ALIASES.items()}
    rows = []
    for name in BENCHMARK_MAPS:
        try:
            src = locate_map(name, root)
        except DataNotFoundError:
            src = None
        rows.append(
            {
                "name": name,
                "alias": aliases.get(name, name),
                "available": src is not None and src.path is not None,
                "path": None if src is None or src.path is None else str(src.path),
                "generated": src is not None and src.generated,
                "generatable": is_generatable(name),
                "scenarios": {k: len(list_scens(name, k, root)) for k in ("random", "even")},
            }
        )
    lines = [f"data folder: {root}"]
    for r in rows:
        where = r["path"] or ("generated" if r["generated"] else "missing (mapf-gym data fetch)")
        scens = r["scenarios"]
        lines.append(
            f"  {r['name']:<24} {r['alias']:<10} {where}"
            f"  [{scens['random']} random, {scens['even']} even scenarios]"
        )
    emit(args, {"data_dir": str(root), "maps": rows}, "\n".join(lines))
    return EXIT_OK


def _path(args: argparse.Namespace) -> int:
    root = data_dir(args.data_dir)
    emit(args, {"data_dir": str(root), "exists": root.is_dir()}, str(root))
    return EXIT_OK
