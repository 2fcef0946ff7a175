"""Results as JSON: the one place where findings, verdicts, channel checks and reports become the
JSON that `camdrum validate --json` writes.

A result's dataclass fields are its JSON keys, in order. Field metadata marks what is not
written: `PRIVATE` (fitted objects the plots and the words need) and `OPTIONAL` (a key
written only when it has a value).
"""
from __future__ import annotations

import math
from dataclasses import fields, is_dataclass
from enum import Enum

import numpy as np

PRIVATE = {"json": False}
OPTIONAL = {"optional": True}


def to_json(o):
    """A result as JSON can carry it; a non-finite number (a candidate whose simulation blew up) as null."""
    if is_dataclass(o) and not isinstance(o, type):
        return {f.name: to_json(getattr(o, f.name)) for f in fields(o)
                if f.metadata.get("json", True) and not (f.metadata.get("optional") and getattr(o, f.name) is None)}
    if isinstance(o, Enum):
        return to_json(o.value)
    if isinstance(o, dict):
        return {str(k): to_json(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [to_json(v) for v in o]
    if isinstance(o, np.ndarray):
        return to_json(o.tolist())
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o
