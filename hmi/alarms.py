"""Alarms: a condition on a tag per alarm, raised while it holds, with a history kept on disk.

The history is an append-only JSON Lines file in the state folder. On start the
monitor reads it back, so an alarm that was active when the HMI stopped is still
known as active, and the technician sees what happened overnight.
"""
from __future__ import annotations

from typing import Any, Callable

from hmi.logbook import AppendLog


class AlarmMonitor:
    def __init__(self, alarms: list, log: AppendLog, wall_clock: Callable[[], int]):
        """`alarms`: `hmi.hmi_config.AlarmDef`s; `wall_clock()`: Unix time in integer ns (for the record)."""
        self.alarms, self.log, self._clock = alarms, log, wall_clock
        self._history = log.read()
        self._active: dict[str, bool] = {}
        for rec in self._history:
            self._active[rec["alarm"]] = rec["state"] == "raised"

    def update(self, values: dict[str, Any]) -> list[dict]:
        """Compare the alarm tags in `values` with the known state; record and return the transitions."""
        events = []
        for a in self.alarms:
            if a.tag not in values:
                continue
            on = a.condition.holds(values[a.tag])
            if on != self._active.get(a.id, False):
                rec = {"t_ns": self._clock(), "alarm": a.id, "text": a.text,
                       "state": "raised" if on else "cleared"}
                self.log.append(rec)
                self._history.append(rec)
                self._active[a.id] = on
                events.append(rec)
        return events

    def active(self) -> list[str]:
        return [a.id for a in self.alarms if self._active.get(a.id)]

    def history(self, limit: int = 200) -> list[dict]:
        return self._history[-limit:]
