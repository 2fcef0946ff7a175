"""Tangential speed reached vs wanted, all seven speeds (thesis: within about 0.01 km/h).

The drive's preset resolution decides what is possible: a preset of the nfo-sinus
profile is Hz x10, one count = 0.1 Hz = 0.0745 km/h of drum speed, so the seven
presets rounded to 0.1 Hz miss by up to half a count (0.037 km/h). A drive that
takes its presets in Hz x100 (the abb-style profile here) holds 0.01 km/h.
"""
from __future__ import annotations

import pytest

from drive_sim.plant_api import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from drive_sim.profile import Role, load_profile
from networks.program_file import PRESET_SPEEDS_KMH, supply_hz_for

THESIS_KMH = 0.01


def resolution_bound_kmh(profile_name: str) -> float:
    """Half a count of the coarsest preset register, as tangential speed [km/h]."""
    profile = load_profile(profile_name)
    scale = min(profile.field(Role(f"preset_{k}")).scale for k in range(1, 8))
    return 0.5 / scale / SUPPLY_HZ_PER_DRUM_HZ * KMH_PER_DRUM_HZ


def run_all_speeds(h, tags, profile: str):
    s = h.session(tags, h.program(*[(v, 6) for v in PRESET_SPEEDS_KMH]), profile=profile, cycle_ms=20.0)
    h.start_program(s)
    s.run_program(timeout_s=120)
    return s.summary()


@pytest.mark.parametrize("profile", ["nfo-sinus", "abb-style"])
def test_speed_reached_within_what_the_drive_allows(h, tags, profile):
    summary = run_all_speeds(h, tags, profile)
    assert summary["completed"]
    steps = summary["steps"]
    assert [s["speed_kmh_wanted"] for s in steps] == list(PRESET_SPEEDS_KMH)
    bound = max(resolution_bound_kmh(profile), 1e-9)
    drive = load_profile(profile)
    for s, hz in zip(steps, drive.limits.presets_hz):
        stored = round(hz * drive.field(Role.preset_1).scale) / drive.field(Role.preset_1).scale
        expected_error = (stored - supply_hz_for(s["speed_kmh_wanted"])) / SUPPLY_HZ_PER_DRUM_HZ * KMH_PER_DRUM_HZ
        assert abs(s["error_kmh"]) <= bound + 1e-4  # the summary rounds to 0.1 m/h
        assert s["error_kmh"] == pytest.approx(expected_error, abs=2e-4)  # the drum holds the preset exactly
    if profile == "nfo-sinus":
        assert bound == pytest.approx(0.0373, abs=1e-4) and bound > THESIS_KMH  # Hz x10 cannot do 0.01 km/h
    else:
        assert max(abs(s["error_kmh"]) for s in steps) <= THESIS_KMH
