"""S7-1200 instructions: ``from plc.instructions import TON, R_TRIG, CTU, ...``.

Stateful ones are classes whose instances are called each scan with the scan
context first: ``q = ton(s, IN=..., PT=ms)``. Stateless ones are functions.
"""
from plc.instructions.bistable import RS, SR
from plc.instructions.counters import CTD, CTU, CTUD
from plc.instructions.edges import F_TRIG, N, N_TRIG, P, P_TRIG, R_TRIG
from plc.instructions.hsc import HSC, HSC_ADDRESSES
from plc.instructions.move_math import CMP, IN_RANGE, LIMIT, MOVE, NORM_X, OUT_RANGE, SCALE_X
from plc.instructions.timers import TOF, TON, TONR, TP

__all__ = ["TP", "TON", "TOF", "TONR", "R_TRIG", "F_TRIG", "P", "N", "P_TRIG", "N_TRIG",
           "SR", "RS", "CTU", "CTD", "CTUD", "MOVE", "NORM_X", "SCALE_X", "LIMIT",
           "IN_RANGE", "OUT_RANGE", "CMP", "HSC", "HSC_ADDRESSES"]
