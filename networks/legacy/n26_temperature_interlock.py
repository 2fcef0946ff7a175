"""Network 26: the temperature interlock, per thermometer.

Each thermometer has an active flag and a lower and an upper limit. Once an
active thermometer's reading has reached lower + 1 °C (the hysteresis), its
"interval" light comes on and its stop is armed; armed and outside
[lower, upper] gives the temperature stop trigger. Deactivating a thermometer
disarms it. Readings that are not temperatures (wire break) are left to
network 27.
"""
from __future__ import annotations

from plc.program import Network

from networks.legacy.n25_read_thermocouples import valid_reading

HYSTERESIS_C = 1.0


class TemperatureInterlock(Network):
    number = 26
    title = "Temperature interlock"

    def run(self, s) -> None:
        trigger = False
        for n in range(1, 5):
            if not s[f"TC{n}_Active"]:
                s[f"TC{n}_Interval"] = False
                continue
            if not valid_reading(s[f"TC{n}_Raw"]):
                continue
            t, lower, upper = s[f"TC{n}_C"], s[f"TC{n}_Lower"], s[f"TC{n}_Upper"]
            if t >= lower + HYSTERESIS_C:
                s[f"TC{n}_Interval"] = True
            if s[f"TC{n}_Interval"] and (t < lower or t > upper):
                trigger = True
        s["Stop_Temperature"] = trigger
