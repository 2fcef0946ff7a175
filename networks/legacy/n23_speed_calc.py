"""Network 23: rotational frequency and tangential speed.

For the active step, the programmed drive frequency (its preset) / 16.1 is the
drum's rotational frequency [Hz] (eq. 1.26), and x 12 km/h the tangential speed
(eq. 1.27). The same for the drive's actual output frequency, and for each of
the seven presets on the velocity screen.
"""
from __future__ import annotations

from drive_sim.plant_api import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from plc.program import Network


def drum_hz(supply_hz: float) -> float:
    """Drum rotational frequency [Hz] from the drive frequency [Hz] (eq. 1.26: 16.1 Hz per drum Hz)."""
    return supply_hz / SUPPLY_HZ_PER_DRUM_HZ


def tangential_kmh(drum_hz_: float) -> float:
    """Tangential drum speed [km/h] from its rotational frequency [Hz] (eq. 1.27: 12 km/h per Hz)."""
    return drum_hz_ * KMH_PER_DRUM_HZ


class SpeedCalc(Network):
    number = 23
    title = "Rotational frequency and tangential speed"

    def run(self, s) -> None:
        step = max(s["Step_Number"], 1)
        preset = s[f"Step{step}_Preset"]
        s["Active_Preset"] = preset
        s["Step_Target"] = s[f"Step{step}_Rotations"]
        wanted = drum_hz(s[f"Preset{preset}_Hz"]) if preset else 0.0
        s["Drum_Hz_Wanted"] = wanted
        s["Speed_Wanted_kmh"] = tangential_kmh(wanted)
        s["Speed_Actual_kmh"] = tangential_kmh(drum_hz(s["Drive_Output_Hz"]))
        for k in range(1, 8):
            s[f"Preset{k}_kmh"] = tangential_kmh(drum_hz(s[f"Preset{k}_Hz"]))
