"""Network 28: cooling control.

With cooling on (På/av), the hottest valid thermometer above the cooling limit
engages the chosen method: the 24 VDC air stream or the 230 VAC fan (the method
switch picks exactly one). It drops out again 1 °C below the limit, so the
relays do not chatter around it.
"""
from __future__ import annotations

from plc.program import Network

from networks.legacy.n25_read_thermocouples import valid_reading

HYSTERESIS_C = 1.0


class CoolingControl(Network):
    number = 28
    title = "Cooling control"

    def run(self, s) -> None:
        temps = [s[f"TC{n}_C"] for n in range(1, 5) if valid_reading(s[f"TC{n}_Raw"])]
        hottest = max(temps) if temps else None
        demand = s["Cooling_Demand"]
        if not s["Cooling_On"] or hottest is None:
            demand = False
        elif hottest > s["Cooling_Limit"]:
            demand = True
        elif hottest < s["Cooling_Limit"] - HYSTERESIS_C:
            demand = False
        s["Cooling_Demand"] = demand
        fan = s["Cooling_Method"]
        s["Air_Run"] = demand and not fan
        s["Fan_Run"] = demand and fan
