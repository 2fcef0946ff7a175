"""Network 27 (INFERRED; the thesis does not describe it): thermocouple faults.

A channel reading 32767 (wire break) or anything outside the type K range
raises that thermometer's fault light; a fault on an active thermometer is a
stop trigger, armed or not, since the interlock can no longer watch it.
"""
from __future__ import annotations

from plc.ladder import NC, NO, OUT_RANGE, R, S, Coil, LadderNetwork, Rung

from networks.n25_read_thermocouples import TYPE_K_HIGH, TYPE_K_LOW


class ThermocoupleFaults(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(27, "Thermocouple faults (inferred)", [
            Rung(R("#trigger")),
            *(Rung(OUT_RANGE(TYPE_K_LOW, f"TC{n}_Raw", TYPE_K_HIGH), Coil(f"TC{n}_Fault"), NC("#trigger"),
                   NO(f"TC{n}_Active"), S("#trigger"), comment=f"TC{n}: not a type K temperature")
              for n in range(1, 5)),
            Rung(NO("#trigger"), Coil("Stop_TC_Fault")),
        ], comment=__doc__)
