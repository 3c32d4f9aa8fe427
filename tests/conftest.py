"""Shared fixtures: locate the benchmark data in ../shared (or $MAPF_GYM_SHARED)."""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]


def shared_dir() -> Path | None:
    """The shared data folder, or None when it is not there."""
    env = os.environ.get("MAPF_GYM_SHARED")
    candidates = [Path(env)] if env else []
    candidates.append(ROOT.parent / "shared")
    for c in candidates:
        if (c / "movingai" / "maps").is_dir():
            return c
    return None


@pytest.fixture(scope="session")
def shared() -> Path:
    """Path of ../shared; skips the test when the data is absent."""
    d = shared_dir()
    if d is None:
        pytest.skip("shared benchmark data not found (set MAPF_GYM_SHARED)")
    return d


@pytest.fixture(scope="session")
def movingai(shared: Path) -> Path:
    """Path of ../shared/movingai (maps/ and scens/)."""
    return shared / "movingai"


@pytest.fixture(scope="session")
def smart_plans(shared: Path) -> Path:
    """Path of ../shared/smart-plans."""
    return shared / "smart-plans"


@pytest.fixture(scope="session")
def smart_plan(shared: Path):
    """Loader of one ``smart-plans`` file: ``smart_plan(name) -> (plan, instance)``.

    The instance is the first ``<agents>`` robots of ``<map>-random-1.scen``; a file that
    is not in the shared data skips the test.
    """
    import re

    from mapf_gym.maps import load_instance
    from mapf_gym.plan.io import read_plan

    def load(name: str):
        if not (shared / "smart-plans" / name).exists():
            pytest.skip(f"{name} is not in the shared data")
        m = re.match(r"(?P<map>.+)-random-1-(?P<agents>\d+)\.paths\.txt$", name)
        mv = shared / "movingai"
        scen = mv / "scens" / f"{m['map']}-random-1.scen"
        inst = load_instance(mv / "maps" / f"{m['map']}.map", scen, int(m["agents"]))
        return read_plan(shared / "smart-plans" / name), inst

    return load


@pytest.fixture(scope="session")
def load_script() -> Callable[[str], ModuleType]:
    """Import a script of the repository by path (``"benchmarks/env_speed.py"``)."""

    def load(relpath: str) -> ModuleType:
        path = ROOT / relpath
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load
