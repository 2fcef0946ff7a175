"""What the bench is doing, from the PLC's own state: the panel's run state and what stopped it.

The panel must not guess from the last button pressed: a start can be refused, a stop
takes seconds of ramp, a fault stops the drum on its own. So the state is read from
what the drive reports back (its output frequency and the run bit of the command it
holds) and the program's stop triggers, every push. Three values are derived and pushed
like tags (names that are not in the tag table, so they cannot be written):

- `Bench_State`: fault, refused, running, stopping or stopped (that order of precedence);
- `Start_Blocked`: a refused start whose cause still stands; it clears itself once the
  cause is gone (the PLC's own `Start_Refused` stands until the next good start);
- `Temp_Trip`: the thermometer that raised a temperature stop, its reading and the limit
  it crossed, taken when the stop came and kept while it stands.
"""
from __future__ import annotations

from typing import Any

DERIVED = ("Bench_State", "Start_Blocked", "Temp_Trip")
TURNING_HZ = 0.2
"""Drive output frequency [Hz] above which the drum is taken to turn (the drive reads back 0.1 Hz steps)."""
RUN_BIT = 0x001
"""Bit 0 of the command the drive reads back (SMODE 16#081 / 16#101: run)."""
FAULTS = ("Comm_Fault", "Drive_Fault", "Stop_Temperature", "Stop_TC_Fault", "Stop_Write_Fault")
START_CAUSES = ("Comm_Fault", "Drive_Fault", "Stop_Temperature", "Stop_TC_Fault")
"""What makes network 22 refuse a start; `Start_Blocked` holds while one of them stands."""


def bench_state(v: dict[str, Any]) -> str:
    """The run state from the PLC's values: fault > refused > running > stopping > stopped."""
    if any(v.get(k) for k in FAULTS) or v.get("Drive_Stop_Cause", 0):
        return "fault"
    if start_blocked(v):
        return "refused"
    turning = abs(v.get("Drive_Output_Hz") or 0.0) > TURNING_HZ
    run_bit = bool(int(v.get("Drive_Command") or 0) & RUN_BIT)
    if run_bit and (turning or v.get("Program_Active")):
        return "running"
    if turning:
        return "stopping"
    return "stopped"


def start_blocked(v: dict[str, Any]) -> bool:
    return bool(v.get("Start_Refused")) and (any(v.get(k) for k in START_CAUSES) or not v.get("Drive_Bus_Standby"))


def out_of_interval(v: dict[str, Any]) -> dict | None:
    """The active thermometer furthest outside its interval: {tc, value, limit, side}, or None."""
    worst = None
    for n in range(1, 5):
        if not v.get(f"TC{n}_Active", True):
            continue
        value, lower, upper = v.get(f"TC{n}_C"), v.get(f"TC{n}_Lower"), v.get(f"TC{n}_Upper")
        if value is None or lower is None or upper is None:
            continue
        for side, limit, excess in (("upper", upper, value - upper), ("lower", lower, lower - value)):
            if excess > 0 and (worst is None or excess > worst[0]):
                worst = (excess, {"tc": n, "value": value, "limit": limit, "side": side})
    return worst[1] if worst else None


class RunState:
    """The derived values, kept from push to push (the trip is remembered while its stop stands)."""

    def __init__(self):
        self.trip: dict | None = None

    def derive(self, v: dict[str, Any]) -> dict[str, Any]:
        if not v.get("Stop_Temperature"):
            self.trip = None
        elif self.trip is None:
            self.trip = out_of_interval(v) or {"tc": None}
        return {"Bench_State": bench_state(v), "Start_Blocked": start_blocked(v), "Temp_Trip": self.trip}
