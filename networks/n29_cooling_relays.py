"""Network 29: the cooling relays.

Combines the run signals of network 28, the test buttons and the motor-fan bit
into the outputs: %Q0.0 air-stream valve, %Q0.1 fan outlet (main regulator),
%Q0.2 motor-casing fan.
"""
from __future__ import annotations

from plc.ladder import NO, Coil, LadderNetwork, Parallel, Rung


class CoolingRelays(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(29, "Cooling relays", [
            Rung(Parallel(NO("Air_Run"), NO("Test_Air")), Coil("Air_Valve")),
            Rung(Parallel(NO("Fan_Run"), NO("Test_Fan")), Coil("Fan_Outlet")),
            Rung(NO("Motor_Fan"), Coil("Motor_Casing_Fan")),
        ], comment=__doc__)
