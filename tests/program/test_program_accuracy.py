"""Tangential speed reached vs wanted, all seven speeds: the thesis's "within roughly 1/100 km/h".

The drive's preset resolution decides what is possible. One count of a 0.1 Hz preset is
0.1 / 16.1 Hz per drum Hz × 12 km/h = 0.0745 km/h, so presets rounded to 0.1 Hz miss by up
to half a count, 0.037 km/h: more than the thesis measured. The `nfo-sinus` profile
therefore assumes 0.01 Hz presets (one count = 0.0075 km/h); the Hz×10 reading is kept as
the `nfo-sinus-hz10` variant, and `abb-style` has 0.01 Hz presets as well.
The oracle is the thesis's arithmetic (eq. 1.26-1.27), written out here, not the code's.
"""
from __future__ import annotations

import pytest

from job.session import DriveOptions
from rig.profile import Role, load_profile

THESIS_KMH = 0.01
"""Conclusions: "Tangential speeds are found to be within roughly 1/100 km/h from the desired value"."""
SPEEDS_KMH = (12, 18, 20, 25, 35, 40, 45)
"""The seven program speeds (thesis §3.6)."""


def thesis_error_kmh(speed_kmh: float, counts_per_hz: int) -> float:
    """Drum speed error [km/h] of the preset nearest `speed_kmh`: 16.1 Hz drive = 1 Hz drum = 12 km/h."""
    wanted_hz = speed_kmh / 12 * 16.1
    stored_hz = round(wanted_hz * counts_per_hz) / counts_per_hz
    return (stored_hz - wanted_hz) / 16.1 * 12


def run_all_speeds(h, tags, profile: str):
    s = h.session(tags, h.program(*[(v, 6) for v in SPEEDS_KMH]), drive=DriveOptions(profile=profile))
    h.start_program(s)
    s.run_program(timeout_s=120)
    return s.summary()


@pytest.mark.parametrize("profile,counts_per_hz", [("nfo-sinus", 100), ("nfo-sinus-hz10", 10),
                                                   ("abb-style", 100)])
def test_speed_reached_at_all_seven_speeds(h, tags, profile, counts_per_hz):
    drive = load_profile(profile)
    assert {drive.field(Role(f"preset_{k}")).scale for k in range(1, 8)} == {counts_per_hz}
    summary = run_all_speeds(h, tags, profile)
    assert summary["completed"]
    steps = summary["steps"]
    assert [s["speed_kmh_wanted"] for s in steps] == list(SPEEDS_KMH)
    for s in steps:
        # the drum holds the stored preset exactly; the summary rounds to 0.1 m/h
        assert s["error_kmh"] == pytest.approx(thesis_error_kmh(s["speed_kmh_wanted"], counts_per_hz), abs=2e-4)
    worst = max(abs(s["error_kmh"]) for s in steps)
    if counts_per_hz == 100:
        assert worst <= THESIS_KMH   # 0.01 Hz presets hold what the thesis measured
    else:
        assert 0.035 < worst <= 0.0373   # 0.1 Hz presets cannot: 18 km/h -> 24.2 Hz -> 18.037 km/h
