"""Network 21: the count-limit stop trigger.

The trigger rises once the running program's rotations since reset reach the
count limit (the program is then complete), and stands while the count stays
at or above the limit, until a reset (network 18) brings it back below. A count
that coasts up to the limit after another stop does not raise it.
"""
from __future__ import annotations

from plc.ladder import CMP, NC, NO, S, Coil, LadderNetwork, Parallel, Rung


class CountLimit(LadderNetwork):
    def __init__(self) -> None:
        super().__init__(21, "Count limit", [
            Rung(CMP("Rotations_Since_Reset", ">=", "Count_Limit"), Coil("Count_Limit_Reached"), Coil("#reached")),
            Rung(NO("Stop_Count_Limit"), Coil("#standing")),
            Rung(NO("#reached"), Parallel(NO("Program_Active"), NO("#standing")), Coil("#trigger"),
                 comment="rises only while the program runs, then stands until the count is below the limit"),
            Rung(NO("#trigger"), NC("#standing"), S("Program_Completed")),
            Rung(NO("#trigger"), Coil("Stop_Count_Limit")),
        ], comment=__doc__)
