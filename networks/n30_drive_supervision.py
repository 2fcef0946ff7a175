"""Network 30 (INFERRED; the thesis's program has 29 networks): drive supervision.

The program believes the drum turns while the drive has acknowledged its run command
(`Run_Commanded`, network 4) and the program is active. The drive can still stop by
itself: it trips (its comm-loss watchdog, a fault), it is switched to local control at
its front, or its run command is lost (a stop from elsewhere). Its read-back then
disagrees with what was commanded (networks 6-8): MODE is not bus, the command word is
not run, or the output frequency is near 0 Hz.

Only read-backs taken after the run was acknowledged count: the mode, and then the
output frequency, read since (the read cycle goes mode, command, output), so a value
read before the run cannot raise it, however slow the read cycle is. A disagreement that
holds for 500 ms (TON, more than a read cycle at the default cycle: two reads in a row)
raises the `Stop_Drive` trigger: network 17 stops the program with stop reason 7, and
`Drive_Stop_Cause` says what disagreed. The next start clears both.

Bound (docs/program.md): one read cycle until the disagreement is read, 500 ms, one scan
for network 17: under 1 s at the default 10 ms cycle and 9600 Bd.
"""
from __future__ import annotations

from plc.ladder import CMP, NC, NO, P, R, S, TON, Coil, Const, LadderNetwork, MOVE, Parallel, Rung

from networks.drive_map import READ_CYCLE, DriveMap

CONFIRM_MS = 500
MIN_OUTPUT_HZ = 0.5
"""Below this the drive gives no output: the 5 s per 50 Hz ramp passes it 50 ms after the run."""
READS_STOPPED, NOT_BUS, NO_OUTPUT = 1, 2, 3
CAUSES = {READS_STOPPED: "reads back stopped: a trip or a stop from elsewhere",
          NOT_BUS: "left bus mode: local control", NO_OUTPUT: "no output frequency"}
"""Drive_Stop_Cause: what the read-back said."""


def after(tag: str) -> Const:
    """The read step that follows `tag`'s read: networks 6-14 move on to it when that read ends."""
    step = [t for t, _ in READ_CYCLE].index(tag)
    return Const((step + 1) % len(READ_CYCLE), f"after {tag}")


class DriveSupervision(LadderNetwork):
    def __init__(self, drive: DriveMap) -> None:
        super().__init__(30, "Drive supervision (inferred)", [
            Rung(NO("Run_Commanded"), NO("Program_Active"), Coil("#believes"),
                 comment="the program believes the drum turns"),
            Rung(NO("MB_DONE"), CMP("Read_Step", "<>", "#last_step"), Coil("#read"),
                 comment="a read ended well in this scan (networks 6-14 moved on)"),
            Rung(MOVE(IN="Read_Step", OUT1="#last_step")),
            Rung(NC("#believes"), Parallel(R("#mode_read"), R("#fresh")),
                 comment="not running: the read-backs taken so far do not count"),
            Rung(NO("#believes"), NO("#read"), CMP("Read_Step", "==", after("Drive_Mode")), S("#mode_read")),
            Rung(NO("#mode_read"), NO("#read"), CMP("Read_Step", "==", after("Drive_Output_Hz")), S("#fresh"),
                 comment="mode, command and output frequency all read since the run was acknowledged"),
            Rung(MOVE(IN=Const(0, "agrees"), OUT1="#cause")),
            Rung(CMP("Drive_Output_Hz", "<", Const(MIN_OUTPUT_HZ, "Hz")),
                 MOVE(IN=Const(NO_OUTPUT, "no output"), OUT1="#cause")),
            Rung(CMP("Drive_Command", "<>", Const(drive.run_value, "run")),
                 MOVE(IN=Const(READS_STOPPED, "reads stopped"), OUT1="#cause")),
            Rung(NC("Drive_Bus_Standby"), MOVE(IN=Const(NOT_BUS, "not bus"), OUT1="#cause"),
                 comment="the most telling cause last: not in bus mode, then stopped, then no output"),
            Rung(NO("#fresh"), CMP("#cause", "<>", 0), TON("Disagrees", PT=Const(CONFIRM_MS, "ms")),
                 Parallel(S("Stop_Drive"), MOVE(IN="#cause", OUT1="Drive_Stop_Cause")),
                 comment="the drive stopped by itself: network 17 stops the program"),
            Rung(P("Start_Button", "#Start_M"), NO("Program_Mode"),
                 Parallel(R("Stop_Drive"), MOVE(IN=Const(0, "none"), OUT1="Drive_Stop_Cause")),
                 comment="the next start clears it"),
        ], comment=__doc__)
