"""Network 28: cooling control.

With cooling on (På/av), the hottest valid thermometer above the cooling limit
engages the chosen method: the 24 VDC air stream or the 230 VAC fan (the method
switch picks exactly one). It drops out again 1 °C below the limit, so the
relays do not chatter around it.
"""
from __future__ import annotations

from plc.ladder import CMP, IN_RANGE, MAX, NC, NO, R, S, SUB, Coil, Const, LadderNetwork, MOVE, Parallel, Rung

from networks.n25_read_thermocouples import TYPE_K_HIGH, TYPE_K_LOW

HYSTERESIS_C = 1.0


class CoolingControl(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(28, "Cooling control", [
            Rung(Parallel(R("#valid"), MOVE(IN=Const(float("-inf"), "none yet"), OUT1="#hottest"))),
            *(Rung(IN_RANGE(TYPE_K_LOW, f"TC{n}_Raw", TYPE_K_HIGH), MAX(IN1="#hottest", IN2=f"TC{n}_C", OUT="#hottest"),
                   S("#valid"), comment=f"TC{n}: the hottest valid reading") for n in range(1, 5)),
            Rung(MOVE(IN="Cooling_Demand", OUT1="#demand")),
            Rung(Parallel(NC("Cooling_On"), NC("#valid")), R("#demand"), Coil("#off"),
                 comment="cooling off, or nothing to measure"),
            Rung(NC("#off"), CMP("#hottest", ">", "Cooling_Limit"), Coil("#above"), S("#demand")),
            Rung(NC("#off"), NC("#above"), SUB(IN1="Cooling_Limit", IN2=Const(HYSTERESIS_C, "°C hysteresis"),
                                                OUT="#drop_out"),
                 CMP("#hottest", "<", "#drop_out"), R("#demand"), comment="drops out 1 °C below the limit"),
            Rung(NO("#demand"), Coil("Cooling_Demand")),
            Rung(NC("Cooling_Method"), NO("#demand"), Coil("Air_Run"), comment="method FALSE: the air stream"),
            Rung(NO("Cooling_Method"), NO("#demand"), Coil("Fan_Run"), comment="method TRUE: the fan"),
        ], comment=__doc__)
