"""Network 23: rotational frequency and tangential speed.

For the active step, the programmed drive frequency (its preset) / 16.1 is the
drum's rotational frequency [Hz] (eq. 1.26), and x 12 km/h the tangential speed
(eq. 1.27). The same for the drive's actual output frequency, and for each of
the seven presets on the velocity screen.
"""
from __future__ import annotations

from rig.constants import KMH_PER_DRUM_HZ, SUPPLY_HZ_PER_DRUM_HZ
from plc.ladder import CMP, DIV, MAX, MUL, Const, Indexed, LadderNetwork, MOVE, Parallel, Rung

HZ = Const(SUPPLY_HZ_PER_DRUM_HZ, "Hz per drum Hz (eq. 1.26)")
KMH = Const(KMH_PER_DRUM_HZ, "km/h per drum Hz (eq. 1.27)")


def drum_hz(supply_hz: float) -> float:
    """Drum rotational frequency [Hz] from the drive frequency [Hz] (eq. 1.26: 16.1 Hz per drum Hz)."""
    return supply_hz / SUPPLY_HZ_PER_DRUM_HZ


def tangential_kmh(drum_hz_: float) -> float:
    """Tangential drum speed [km/h] from its rotational frequency [Hz] (eq. 1.27: 12 km/h per Hz)."""
    return drum_hz_ * KMH_PER_DRUM_HZ


def speed(hz, out: str, drum: str = "#drum") -> list:
    """DIV by 16.1 then MUL by 12: a drive frequency as the drum's tangential speed (eqs. 1.26, 1.27)."""
    return [DIV(IN1=hz, IN2=HZ, OUT=drum), MUL(IN1=drum, IN2=KMH, OUT=out)]


class SpeedCalc(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(23, "Rotational frequency and tangential speed", [
            Rung(MAX(IN1="Step_Number", IN2=1, OUT="#step"),
                 MOVE(IN=Indexed("Step{}_Preset", "#step"), OUT1="#preset"),
                 MOVE(IN="#preset", OUT1="Active_Preset"),
                 MOVE(IN=Indexed("Step{}_Rotations", "#step"), OUT1="Step_Target"),
                 comment="the active step (step 1 before the program starts)"),
            Rung(Parallel((CMP("#preset", "<>", 0), DIV(IN1=Indexed("Preset{}_Hz", "#preset"), IN2=HZ, OUT="#wanted")),
                          (CMP("#preset", "==", 0), MOVE(IN=0.0, OUT1="#wanted"))),
                 comment="the wanted drum frequency (eq. 1.26)"),
            Rung(MOVE(IN="#wanted", OUT1="Drum_Hz_Wanted"), MUL(IN1="#wanted", IN2=KMH, OUT="Speed_Wanted_kmh")),
            Rung(*speed("Drive_Output_Hz", "Speed_Actual_kmh"), comment="what the drive delivers"),
            *(Rung(*speed(f"Preset{k}_Hz", f"Preset{k}_kmh"), comment=f"preset {k} on the velocity screen")
              for k in range(1, 8)),
        ], comment=__doc__)
