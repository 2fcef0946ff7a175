"""Stateless instructions: MOVE, NORM_X, SCALE_X, LIMIT, range comparators.

Plain functions of their inputs. Arithmetic is done in Python floats (double);
the result is rounded to Real (single) when written to a Real tag, as the S7
rounds each Real operation (a deviation in the last bit only for chains of operations).
"""
from __future__ import annotations

import operator
from typing import Any

_COMPARE = {"==": operator.eq, "<>": operator.ne, ">": operator.gt,
            ">=": operator.ge, "<": operator.lt, "<=": operator.le}


def MOVE(IN: Any) -> Any:
    """MOVE: OUT1 := IN (the write to the destination tag is range-checked there)."""
    return IN


def NORM_X(MIN: float, VALUE: float, MAX: float) -> float:
    """NORM_X: OUT = (VALUE - MIN) / (MAX - MIN); values outside [MIN, MAX] extrapolate.

    MIN == MAX would divide by zero; the S7 then sets ENO FALSE. Here it raises ValueError.
    """
    if MAX == MIN:
        raise ValueError(f"NORM_X with MIN == MAX == {MIN}")
    return (VALUE - MIN) / (MAX - MIN)


def SCALE_X(MIN: float, VALUE: float, MAX: float) -> float:
    """SCALE_X: OUT = VALUE * (MAX - MIN) + MIN (VALUE normally in [0.0, 1.0])."""
    return VALUE * (MAX - MIN) + MIN


def LIMIT(MN: Any, IN: Any, MX: Any) -> Any:
    """LIMIT: IN clamped to [MN, MX]. With MN > MX the S7 passes IN through (ENO FALSE); so here."""
    if MN > MX:
        return IN
    return MN if IN < MN else MX if IN > MX else IN


def IN_RANGE(MIN: Any, VAL: Any, MAX: Any) -> bool:
    """IN_RANGE: MIN <= VAL <= MAX."""
    return MIN <= VAL <= MAX


def OUT_RANGE(MIN: Any, VAL: Any, MAX: Any) -> bool:
    """OUT_RANGE: VAL < MIN or VAL > MAX."""
    return VAL < MIN or VAL > MAX


def CMP(IN1: Any, op: str, IN2: Any) -> bool:
    """Compare with the S7 operators ==, <>, >, >=, <, <= (as in the LAD compare boxes)."""
    try:
        return _COMPARE[op](IN1, IN2)
    except KeyError:
        raise ValueError(f"compare operator {op!r}; expected one of {' '.join(_COMPARE)}") from None
