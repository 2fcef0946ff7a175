"""Network 29: the cooling relays.

Combines the run signals of network 28, the test buttons and the motor-fan bit
into the outputs: %Q0.0 air-stream valve, %Q0.1 fan outlet (main regulator),
%Q0.2 motor-casing fan.
"""
from __future__ import annotations

from plc.program import Network


class CoolingRelays(Network):
    number = 29
    title = "Cooling relays"

    def run(self, s) -> None:
        s["Air_Valve"] = s["Air_Run"] or s["Test_Air"]
        s["Fan_Outlet"] = s["Fan_Run"] or s["Test_Fan"]
        s["Motor_Casing_Fan"] = s["Motor_Fan"]
