"""Network 27 (INFERRED; the thesis does not describe it): thermocouple faults.

A channel reading 32767 (wire break) or anything outside the type K range
raises that thermometer's fault light; a fault on an active thermometer is a
stop trigger, armed or not, since the interlock can no longer watch it.
"""
from __future__ import annotations

from plc.program import Network

from networks.legacy.n25_read_thermocouples import valid_reading


class ThermocoupleFaults(Network):
    number = 27
    title = "Thermocouple faults (inferred)"

    def run(self, s) -> None:
        trigger = False
        for n in range(1, 5):
            fault = not valid_reading(s[f"TC{n}_Raw"])
            s[f"TC{n}_Fault"] = fault
            trigger = trigger or (fault and s[f"TC{n}_Active"])
        s["Stop_TC_Fault"] = trigger
