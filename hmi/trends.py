"""Trend buffers: the last minutes of drum speed and the four temperatures.

Samples come at the push rate (≤ 10 Hz); a fixed-length ring per signal keeps memory
bounded however long the HMI runs. A page that opens late gets the whole window.
"""
from __future__ import annotations

from collections import deque
from typing import Any


class TrendBuffer:
    def __init__(self, tags: list[str], window_samples: int):
        self.tags = list(tags)
        self._t: deque[int] = deque(maxlen=window_samples)
        self._v: dict[str, deque[float | None]] = {t: deque(maxlen=window_samples) for t in self.tags}

    def add(self, t_ns: int, values: dict[str, Any]) -> dict:
        """Append one sample (missing tags as None); returns it as pushed to the pages."""
        self._t.append(t_ns)
        sample = {}
        for tag in self.tags:
            v = values.get(tag)
            v = float(v) if isinstance(v, (int, float)) else None
            self._v[tag].append(v)
            sample[tag] = v
        return {"t_ns": t_ns, "values": sample}

    def snapshot(self) -> dict:
        return {"tags": self.tags, "t_ns": list(self._t), "values": {t: list(v) for t, v in self._v.items()}}
