"""Network 25: read the four thermocouples.

SM 1231 TC, type K: each channel is an INT in 0.1 °C; 32767 is the module's
overflow / wire-break value. The reading goes to TCn_C in °C as it is (the HMI
shows 3276.7 for a broken wire, as the real panel would).
"""
from __future__ import annotations

from plc.ladder import DIV, Const, LadderNetwork, Rung

TYPE_K_RANGE = (-2700, 13720)
"""Type K span in 0.1 °C (-270 .. 1372 °C): a value outside it is not a temperature."""
TYPE_K_LOW, TYPE_K_HIGH = Const(TYPE_K_RANGE[0], "-270.0 °C"), Const(TYPE_K_RANGE[1], "1372.0 °C")


def valid_reading(raw: int) -> bool:
    """True for a raw SM 1231 value that is a type K temperature (not overflow, underflow or wire break)."""
    return TYPE_K_RANGE[0] <= raw <= TYPE_K_RANGE[1]


class ReadThermocouples(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(25, "Read thermocouples", [
            Rung(DIV(IN1=f"TC{n}_Raw", IN2=Const(10.0, "0.1 °C"), OUT=f"TC{n}_C")) for n in range(1, 5)
        ], comment=__doc__)
