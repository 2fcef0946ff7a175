"""Network 25: read the four thermocouples.

SM 1231 TC, type K: each channel is an INT in 0.1 °C; 32767 is the module's
overflow / wire-break value. The reading goes to TCn_C in °C as it is (the HMI
shows 3276.7 for a broken wire, as the real panel would).
"""
from __future__ import annotations

from plc.program import Network

TYPE_K_RANGE = (-2700, 13720)
"""Type K span in 0.1 °C (-270 .. 1372 °C): a value outside it is not a temperature."""


def valid_reading(raw: int) -> bool:
    """True for a raw SM 1231 value that is a type K temperature (not overflow, underflow or wire break)."""
    return TYPE_K_RANGE[0] <= raw <= TYPE_K_RANGE[1]


class ReadThermocouples(Network):
    number = 25
    title = "Read thermocouples"

    def run(self, s) -> None:
        for n in range(1, 5):
            s[f"TC{n}_C"] = s[f"TC{n}_Raw"] / 10.0
