"""Network 26: the temperature interlock, per thermometer.

Each thermometer has an active flag and a lower and an upper limit. Once an
active thermometer's reading has reached lower + 1 °C (the hysteresis), its
"interval" light comes on and its stop is armed; armed and outside
[lower, upper] gives the temperature stop trigger. Deactivating a thermometer
disarms it. Readings that are not temperatures (wire break) are left to
network 27.
"""
from __future__ import annotations

from plc.ladder import ADD, CMP, IN_RANGE, NC, NO, OUT_RANGE, R, S, Coil, Const, LadderNetwork, MOVE, Rung

from networks.n25_read_thermocouples import TYPE_K_HIGH, TYPE_K_LOW

HYSTERESIS_C = 1.0


def thermometer(n: int) -> list[Rung]:
    tc = f"TC{n}"
    return [
        Rung(NC(f"{tc}_Active"), R(f"{tc}_Interval"), comment=f"{tc}: deactivated, disarmed"),
        Rung(NO(f"{tc}_Active"), IN_RANGE(TYPE_K_LOW, f"{tc}_Raw", TYPE_K_HIGH),
             MOVE(IN=f"{tc}_C", OUT1="#t"), MOVE(IN=f"{tc}_Lower", OUT1="#lower"), MOVE(IN=f"{tc}_Upper", OUT1="#upper"),
             Coil("#watch"), comment=f"{tc}: active and a temperature (a wire break is network 27's)"),
        Rung(NO("#watch"), ADD(IN1="#lower", IN2=Const(HYSTERESIS_C, "°C hysteresis"), OUT="#arm"),
             CMP("#t", ">=", "#arm"), S(f"{tc}_Interval"), comment=f"{tc}: armed at lower + 1 °C"),
        Rung(NO("#watch"), NO(f"{tc}_Interval"), OUT_RANGE("#lower", "#t", "#upper"), S("#trigger"),
             comment=f"{tc}: armed and outside [lower, upper]"),
    ]


class TemperatureInterlock(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(26, "Temperature interlock", [
            Rung(R("#trigger")),
            *(r for n in range(1, 5) for r in thermometer(n)),
            Rung(NO("#trigger"), Coil("Stop_Temperature")),
        ], comment=__doc__)
