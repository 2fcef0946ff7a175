"""Shared fixtures of the discovery tests: the shared data directory, temp CSV writers."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def shared_dir() -> Path:
    return Path(os.environ.get("CAMDRUM_SHARED", REPO.parent / "shared"))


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
