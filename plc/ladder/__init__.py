"""Networks declared as ladder rungs, compiled to fast code, drawn as LAD and shown with their program status.

``from plc.ladder import LadderNetwork, Rung, NO, NC, Coil, S, R, TON, ...``; see
`plc.ladder.elements` for the elements and `docs/runtime.md` (ladder) for the rules.
"""
from plc.ladder.elements import (
    ADD, CMP, CTD, CTU, CTUD, DIV, F_TRIG, IN_RANGE, LIMIT, MAX, MIN, MOVE, MUL, N, NC, NCoil, NO, NORM_X, NOT,
    OUT_RANGE, P, PCoil, R, R_TRIG, S, SCALE_X, SUB, TOF, TON, TONR, TP, Box, Calc, Coil, Const, Indexed,
    LadderError, Modbus_Comm_Load, Modbus_Master, Parallel, Rung, Series,
)
from plc.ladder.network import LadderNetwork

__all__ = ["ADD", "CMP", "CTD", "CTU", "CTUD", "DIV", "F_TRIG", "IN_RANGE", "LIMIT", "MAX", "MIN", "MOVE", "MUL",
           "N", "NC", "NCoil", "NO", "NORM_X", "NOT", "OUT_RANGE", "P", "PCoil", "R", "R_TRIG", "S", "SCALE_X",
           "SUB", "TOF", "TON", "TONR", "TP", "Box", "Calc", "Coil", "Const", "Indexed", "LadderError",
           "LadderNetwork", "Modbus_Comm_Load", "Modbus_Master", "Parallel", "Rung", "Series"]
