"""The figure `supervision_detect_ms`: how long the program takes to stop on a drive that stopped by itself.

`detect_ms(how)` runs the demo from the default start on the emulated drive, makes the drive stop by
itself 5 s in, and times it to the stop the program records (network 30's alarm, then network 17's stop
reason 7). `measure()` does it for every way (`CASES`) at the default 10 ms cycle, in virtual time, so
the figure is the same on any machine; its headline is the worst of the direct ones (goal <= 2000 ms).
"""
from __future__ import annotations

from job.session import Timing, build_session
from networks.actions import DRIVE_STOPS
from networks.n17_stop_request import REASONS

CASES = (*DRIVE_STOPS, "watchdog")
"""`drive trip|local|stop`, and the drive's own comm-loss watchdog: the cable cut for `CUT_S`, so the
watchdog (1 s) trips and the line is back before Modbus_Master gives up (3 x 1 s)."""
CUT_S = 1.5
GIVE_UP_S = 10.0
DRIVE_STOPPED = next(k for k, v in REASONS.items() if v == "drive stopped by itself")


def detect_ms(how: str, at_s: float = 5.0, cycle_ms: float = 10.0, program: str = "demo",
              plant: str = "standin") -> float | None:
    """ms from the drive stopping (for the watchdog: its trip) to the program's stop with reason 7;
    None if none came within `GIVE_UP_S`."""
    if how not in CASES:
        raise ValueError(f"{how!r}: expected one of {', '.join(CASES)}")
    s = build_session(program, plant=plant, timing=Timing(cycle_ms=cycle_ms))
    try:
        s.run_for(at_s)
        if not (s.drive.running and s.cpu.read("Program_Active")):
            raise RuntimeError(f"the program is not running at {at_s:g} s")
        stopped_at = None
        if how == "watchdog":
            s.line.apply("cut", "cable")
        else:
            s.line.apply("drive", how)
            stopped_at = s.elapsed_s
        end = s.elapsed_s + GIVE_UP_S
        while s.elapsed_s < end:
            if how == "watchdog" and s.line.cut and s.elapsed_s >= at_s + CUT_S:
                s.line.apply("restore", "cable")
            s.step()
            if stopped_at is None and not s.drive.running:
                stopped_at = s.elapsed_s
            if s.observer.stops and s.cpu.read("Stop_Reason") == DRIVE_STOPPED:
                return round((s.elapsed_s - stopped_at) * 1000, 1)
        return None
    finally:
        s.close()


def measure(cycle_ms: float = 10.0) -> dict:
    """{"supervision_detect_ms": the worst of trip, local and stop, "supervision_detect_ms_by_case": ...}."""
    by_case = {how: detect_ms(how, cycle_ms=cycle_ms) for how in CASES}
    direct = [by_case[how] for how in DRIVE_STOPS]
    return {"supervision_detect_ms": None if None in direct else max(direct),
            "supervision_detect_ms_by_case": by_case, "supervision_cycle_ms": cycle_ms}
