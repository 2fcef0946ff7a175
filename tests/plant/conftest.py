"""Shared fixtures of the plant tests: the SPEC §6 quarter car and its variants."""
from __future__ import annotations

from pathlib import Path

import pytest

from drive_sim.plant.config import RunConfig, load_run

EXAMPLES = Path(__file__).resolve().parents[2] / "drive_sim" / "plant" / "examples"


@pytest.fixture(scope="session")
def qc_run() -> RunConfig:
    return load_run(EXAMPLES / "quarter_car.yaml")


@pytest.fixture(scope="session")
def flat_run(qc_run) -> RunConfig:
    """The quarter car on a drum without cams."""
    return qc_run.model_copy(update={"cams": []})


@pytest.fixture(scope="session")
def one_bump_run(qc_run) -> RunConfig:
    """Only the 50 mm cam, at s0 = 1.20 m."""
    return qc_run.model_copy(update={"cams": qc_run.cams[:1]})


def at_speed(run: RunConfig, kmh: float) -> RunConfig:
    return run.model_copy(update={"drum": run.drum.model_copy(update={"speed_kmh": kmh})})
