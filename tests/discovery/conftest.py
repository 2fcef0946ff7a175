"""Shared fixtures of the discovery tests: the shared data directory, temp CSV writers."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def shared_dir() -> Path:
    """$CAMDRUM_SHARED, else the nearest `shared/` beside the repository or one of its parents
    (a worktree under /work/wt/ sees the same ../shared as /work/main)."""
    if "CAMDRUM_SHARED" in os.environ:
        return Path(os.environ["CAMDRUM_SHARED"])
    for parent in REPO.parents:
        if (parent / "shared" / "data").is_dir():
            return parent / "shared"
    return REPO.parent / "shared"


@pytest.fixture
def dyno_dir() -> Path:
    d = shared_dir() / "data" / "damper_dyno"
    if not d.is_dir() or not list(d.glob("*.csv")):
        pytest.skip(f"real dyno recordings not found at {d} (set CAMDRUM_SHARED to the shared directory)")
    return d


@pytest.fixture
def write_csv(tmp_path):
    def write(name: str, text: str) -> Path:
        p = tmp_path / name
        p.write_text(text)
        return p
    return write
