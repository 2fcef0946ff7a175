"""Alarms: come, go and acknowledge, with who and when, and a history kept on disk.

An alarm comes when its condition starts to hold and goes when it stops. Faults and
warnings also wait for an operator to acknowledge them; an alarm stays on the panel's
banner until it has gone *and* (if its class needs it) been acknowledged, as on a
comfort panel. Each come, go and acknowledgement is appended to a JSON Lines file in
the state folder; on start the monitor reads it back, so the alarms standing when the
HMI stopped, and who acknowledged what, are all still known.
"""
from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass
from typing import Any, Callable

from hmi.logbook import AppendLog

CLASS_ORDER = {"fault": 0, "warning": 1, "info": 2}
HISTORY = 1000
"""Records kept in memory for the pages; the files keep more."""


@dataclass
class Occurrence:
    """One coming of an alarm, until it has gone and been acknowledged."""

    alarm: str
    alarm_class: str
    text: str
    text_en: str
    needs_ack: bool
    came_ns: int
    went_ns: int | None = None
    acked_by: str | None = None
    acked_ns: int | None = None
    detail: Any = None
    """The alarm's `detail` value when it came (which thermometer tripped, its reading and limit)."""

    @property
    def active(self) -> bool:
        return self.went_ns is None

    @property
    def unacknowledged(self) -> bool:
        return self.needs_ack and self.acked_ns is None

    @property
    def standing(self) -> bool:
        """Still shown on the banner: active, or gone but not yet acknowledged."""
        return self.active or self.unacknowledged

    def as_dict(self) -> dict:
        return asdict(self) | {"active": self.active, "unacknowledged": self.unacknowledged}


class AlarmMonitor:
    def __init__(self, alarms: list, log: AppendLog, wall_clock: Callable[[], int]):
        """`alarms`: `hmi.hmi_config.AlarmDef`s; `wall_clock()`: Unix time in integer ns (for the record)."""
        self.alarms, self.log, self._clock = alarms, log, wall_clock
        self._defs = {a.id: a for a in alarms}
        self._history: deque[dict] = deque(maxlen=HISTORY)
        self._current: dict[str, Occurrence] = {}
        for rec in log.read():
            self._apply(rec)

    def _apply(self, rec: dict) -> None:
        # records written before alarms had acknowledgements said "raised" and "cleared"
        event = rec.get("event") or {"raised": "came", "cleared": "went"}.get(rec.get("state"))
        rec = rec | {"event": event}
        a = self._defs.get(rec.get("alarm"))
        if a is None:   # an alarm no longer configured: kept in the history only
            self._history.append(rec)
            return
        rec.setdefault("class", a.alarm_class)
        t = rec.get("t_ns", 0)
        if event == "came":
            self._current[a.id] = Occurrence(a.id, a.alarm_class, a.text, a.text_en, a.needs_ack, t,
                                             detail=rec.get("detail"))
        elif event == "went" and a.id in self._current:
            self._current[a.id].went_ns = t
        elif event == "acknowledged" and a.id in self._current:
            self._current[a.id].acked_by, self._current[a.id].acked_ns = rec.get("user"), t
        self._history.append(rec)

    def _record(self, a, event: str, **extra: Any) -> dict:
        rec = {"t_ns": self._clock(), "alarm": a.id, "event": event, "class": a.alarm_class,
               "text": a.text, "text_en": a.text_en, **extra}
        self.log.append(rec)
        self._apply(rec)
        return rec

    def update(self, values: dict[str, Any], current: dict[str, Any] | None = None) -> list[dict]:
        """Compare the alarm tags in `values` (the changes) with the known state; record and return what came
        and went. `current`: every value now, for the details an alarm keeps when it comes."""
        events = []
        for a in self.alarms:
            if a.tag not in values:
                continue
            on = a.condition.holds(values[a.tag])
            occ = self._current.get(a.id)
            if on and (occ is None or not occ.active):
                detail = (current or values).get(a.detail) if a.detail else None
                events.append(self._record(a, "came", **({"detail": detail} if detail is not None else {})))
            elif not on and occ is not None and occ.active:
                events.append(self._record(a, "went"))
        return events

    def acknowledge(self, alarm: str, user: str) -> list[dict]:
        """Acknowledge one alarm (its id) or every one ("all") that waits for it; the records written."""
        if alarm != "all" and alarm not in self._defs:
            raise KeyError(f"unknown alarm {alarm!r}")
        ids = list(self._defs) if alarm == "all" else [alarm]
        return [self._record(self._defs[i], "acknowledged", user=user)
                for i in ids if i in self._current and self._current[i].unacknowledged]

    def standing(self) -> list[dict]:
        """What the banner shows: faults first, then warnings, then information; newest first within a class."""
        occ = [o for o in self._current.values() if o.standing]
        occ.sort(key=lambda o: (CLASS_ORDER[o.alarm_class], -o.came_ns))
        return [o.as_dict() for o in occ]

    def active(self) -> list[str]:
        """Ids of the alarms whose condition holds now."""
        return [a.id for a in self.alarms if a.id in self._current and self._current[a.id].active]

    def history(self, limit: int = 200) -> list[dict]:
        return list(self._history)[-limit:]
