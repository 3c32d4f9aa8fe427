"""Shared fixtures: locate the benchmark data in ../shared (or $MAPF_GYM_SHARED)."""

from __future__ import annotations

import os
from pathlib import Path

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
