"""Training replay: step a recorded trace scan by scan and network by network, and ask "why".

Works on the runtime's trace (`plc.trace`, JSON Lines): per scan the queued HMI
writes, modifies and forces, and per network the tags it read and wrote with their
values. One forward pass turns that into a list of *changes* per tag, each with its
position (record, network) and its source: a network's write, an HMI write, a modify,
a force, or "outside" (a value a network read that no traced network had written:
the input image, a Modbus reply landing in memory, startup). Everything else is a
lookup in those lists: the value of any tag at any position, the next breakpoint, and
the why-walk, which goes from an output change to the network that made it, to the
inputs of that network that differ from its previous execution, and from each of
those to where *it* changed, back through earlier networks and scans.

There is no PLC link here at all: a replay cannot write to a live PLC.
"""
from __future__ import annotations

import re
from bisect import bisect_left, bisect_right
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hmi.conditions import Condition
from plc.errors import ConfigError, ReplayError
from plc.tags import TagTable
from plc.trace import read_trace

Pos = tuple[int, int]
"""(record index, network index in that record); -1 is the phase before the networks."""

END = 1 << 30
"""A network index after every network of a record: its end-of-cycle phase."""

MISSING = object()


@dataclass(frozen=True)
class Change:
    pos: Pos
    tag: str
    old: Any
    new: Any
    source: str
    """"network", "hmi write", "modify", "force", "startup" or "outside"."""
    network: int | str | None = None


@dataclass(frozen=True)
class Breakpoint:
    """A network number (`network`), or a tag condition (`condition`) that hits where it becomes true."""

    network: int | None = None
    condition: Condition | None = None

    @classmethod
    def parse(cls, text: str) -> "Breakpoint":
        """``"16"`` or ``"network 16"``: that network; ``"Motor_Run == false"``: that condition."""
        m = re.fullmatch(r"\s*(?:network\s+|N)?(\d+)\s*", text, re.IGNORECASE)
        if m:
            return cls(network=int(m.group(1)))
        try:
            return cls(condition=Condition.parse(text))
        except ValueError as exc:
            raise ValueError(f"breakpoint: expected a network number or a condition; {exc}") from None

    def __str__(self) -> str:
        return f"network {self.network}" if self.network is not None else str(self.condition)


class Replay:
    """A trace, indexed for stepping, value look-ups, breakpoints and the why-walk."""

    def __init__(self, header: dict, records: list[dict], tags: TagTable | None = None):
        self.header, self.records, self.tags = header, records, tags
        self.titles = {n: t for n, t in header.get("networks", [])}
        self.changes: dict[str, list[Change]] = {}
        self._positions: dict[str, list[Pos]] = {}
        self._at: dict[Pos, dict[str, Change]] = {}
        self.steps: list[Pos] = []
        self._by_network: dict[Any, list[Pos]] = {}
        self.scans = [i for i, r in enumerate(records) if r.get("kind") == "scan"]
        self._index()

    @classmethod
    def load(cls, path: str | Path) -> "Replay":
        """Read a trace; the tag table named in its header is used when it can be found."""
        header, records = read_trace(path)
        tags = None
        tags_file = header.get("tags_file")
        if tags_file:
            for candidate in (Path(tags_file), Path(path).parent / Path(tags_file).name):
                if candidate.is_file():
                    try:
                        tags = TagTable.load(candidate)
                    except ConfigError:
                        tags = None
                    break
        return cls(header, records, tags)

    def tag_table(self) -> TagTable:
        if self.tags is None:
            raise ReplayError(f"the trace's tag table {self.header.get('tags_file')!r} was not found")
        return self.tags

    # -- the forward pass ---------------------------------------------------------

    def _index(self) -> None:
        values: dict[str, Any] = {}
        if self.tags is not None:
            values = {t.name: (False if t.type == "Bool" else 0.0 if t.type == "Real" else 0) for t in self.tags}
        self._zero = dict(values)  # memory starts cleared: the value of a tag before its first change

        def change(pos: Pos, tag: str, new: Any, source: str, network=None) -> None:
            old = values.get(tag, MISSING)
            if old is not MISSING and old == new:
                return
            c = Change(pos, tag, None if old is MISSING else old, new, source, network)
            self.changes.setdefault(tag, []).append(c)
            self._positions.setdefault(tag, []).append(pos)
            self._at.setdefault(pos, {})[tag] = c
            values[tag] = new

        for ri, rec in enumerate(self.records):
            pre = (ri, -1)
            for tag, v in rec.get("writes", []):
                change(pre, tag, v, "hmi write")
            for tag, v in rec.get("modifies", []):
                change(pre, tag, v, "modify")
            for tag, v in rec.get("forces", {}).items():
                change(pre, tag, v, "force")
            for k, net in enumerate(rec.get("networks", [])):
                pos = (ri, k)
                self.steps.append(pos)
                self._by_network.setdefault(net["n"], []).append(pos)
                for tag, v in net.get("r", {}).items():
                    change(pos, tag, v, "startup" if rec["kind"] == "startup" else "outside")
                for tag, v in net.get("w", {}).items():
                    change(pos, tag, v, "network", net["n"])
            for tag, v in rec.get("changed", {}).items():
                change((ri, END), tag, v, "startup" if rec["kind"] == "startup" else "outside")

    # -- look-ups -------------------------------------------------------------------

    def value(self, tag: str, pos: Pos) -> Any:
        """The value of `tag` once everything at `pos` has run (MISSING if never seen)."""
        i = bisect_right(self._positions.get(tag, []), pos) - 1
        return self.changes[tag][i].new if i >= 0 else self._initial(tag)

    def _initial(self, tag: str) -> Any:
        return self._zero.get(tag, MISSING)

    def values(self, pos: Pos) -> dict[str, Any]:
        names = [t.name for t in self.tags] if self.tags is not None else sorted(self.changes)
        out = {}
        for name in names:
            v = self.value(name, pos)
            if v is not MISSING:
                out[name] = v
        return out

    def values_after_scan(self, scan_index: int) -> dict[str, Any]:
        return self.values((self.scans[scan_index], END))

    def scan_index_at(self, elapsed_ns: int, loop: bool = False) -> int:
        """The scan running `elapsed_ns` after the first one (playback at the recorded pace)."""
        if not self.scans:
            raise ReplayError("the trace has no scans")
        t0 = self.records[self.scans[0]]["t_ns"]
        span = self.records[self.scans[-1]]["t_ns"] - t0
        if loop and span > 0:
            elapsed_ns %= span
        times = [self.records[i]["t_ns"] - t0 for i in self.scans]
        return max(0, min(len(self.scans) - 1, bisect_right(times, elapsed_ns) - 1))

    def network_title(self, n) -> str:
        return self.titles.get(n, "")

    # -- stepping and breakpoints --------------------------------------------------

    def step_of(self, pos: Pos) -> int:
        """Index in `steps` of the first network at or after `pos`."""
        return min(bisect_left(self.steps, pos), len(self.steps) - 1)

    def next_scan_step(self, step: int, direction: int) -> int:
        """The first network of the next (or previous) record from `steps[step]`."""
        ri = self.steps[step][0]
        if direction > 0:
            i = bisect_left(self.steps, (ri + 1, -1))
            return min(i, len(self.steps) - 1)
        i = bisect_left(self.steps, (ri, -1)) - 1
        return bisect_left(self.steps, (self.steps[i][0], -1)) if i >= 0 else 0

    def run_to(self, step: int, breakpoints: list[Breakpoint]) -> tuple[int, Breakpoint | None]:
        """The first step after `step` where a breakpoint hits; the last step if none does."""
        here = self.steps[step]
        best: tuple[Pos, Breakpoint] | None = None
        for bp in breakpoints:
            hit = self._next_hit(bp, here)
            if hit is not None and (best is None or hit < best[0]):
                best = (hit, bp)
        if best is None:
            return len(self.steps) - 1, None
        return self.step_of(best[0]), best[1]

    def _next_hit(self, bp: Breakpoint, here: Pos) -> Pos | None:
        if bp.network is not None:
            positions = self._by_network.get(bp.network, [])
            i = bisect_right(positions, here)
            return positions[i] if i < len(positions) else None
        cond = bp.condition
        positions = self._positions.get(cond.tag, [])
        for c in self.changes.get(cond.tag, [])[bisect_right(positions, here):]:
            if cond.holds(c.new) and not cond.holds(c.old):
                return c.pos
        return None

    # -- what the page shows ----------------------------------------------------------

    def view(self, step: int) -> dict:
        """Everything about `steps[step]`: the record, its networks, this network's reads and writes."""
        ri, k = self.steps[step]
        rec = self.records[ri]
        net = rec["networks"][k]
        here = self._at.get((ri, k), {})
        forced = {t for t in rec.get("forces", {})}
        modified = {t for t, _ in rec.get("modifies", [])} | {t for t, _ in rec.get("writes", [])}
        reads = [{"tag": t, "value": v, "forced": t in forced, "modified": t in modified,
                  "changed": t in here and here[t].source != "network"}
                 for t, v in net.get("r", {}).items()]
        writes = []
        for t, v in net.get("w", {}).items():
            c = here.get(t)
            writes.append({"tag": t, "old": c.old if c and c.source == "network" else v, "new": v,
                           "changed": bool(c and c.source == "network"), "forced": t in forced})
        return {
            "step": step, "steps": len(self.steps), "record": ri, "kind": rec["kind"],
            "scan": rec.get("scan"), "t_ns": rec.get("t_ns"), "cycle_ns": rec.get("cycle_ns"),
            "t_rel_ns": rec.get("t_ns", 0) - self.records[0].get("t_ns", 0) if self.records else 0,
            "network": net["n"], "title": self.network_title(net["n"]),
            "networks": [{"n": x["n"], "title": self.network_title(x["n"]), "step": self.step_of((ri, j))}
                         for j, x in enumerate(rec["networks"])],
            "reads": reads, "writes": writes, "externals": net.get("x", []),
            "hmi_writes": rec.get("writes", []), "modifies": rec.get("modifies", []),
            "forces": rec.get("forces", {}), "events": rec.get("events", []),
            "values": self.values((ri, k)),
        }

    # -- why ------------------------------------------------------------------------

    def last_change(self, tag: str, pos: Pos, before_writes: bool = False) -> Change | None:
        """The latest change of `tag` at or before `pos`; with `before_writes`, what the network at
        `pos` read, so without its own writes there."""
        positions = self._positions.get(tag, [])
        i = bisect_right(positions, pos) - 1
        changes = self.changes.get(tag, [])
        while i >= 0:
            c = changes[i]
            if c.pos < pos or not (before_writes and c.source == "network"):
                return c
            i -= 1
        return None

    def why(self, tag: str, step: int | None = None, depth: int = 6) -> dict | None:
        """Why `tag` has its value at `steps[step]` (default: the end): the change that set it,
        the network and the inputs that made it so, followed back `depth` levels."""
        pos = self.steps[step] if step is not None else (len(self.records), END)
        c = self.last_change(tag, pos)
        return None if c is None else self._explain(c, depth, set())

    def _explain(self, c: Change, depth: int, seen: set) -> dict:
        ri, k = c.pos
        rec = self.records[ri]
        node = {"tag": c.tag, "old": c.old, "new": c.new, "source": c.source, "network": c.network,
                "title": self.network_title(c.network) if c.network is not None else "",
                "kind": rec["kind"], "scan": rec.get("scan"), "t_ns": rec.get("t_ns"),
                "step": self.step_of(c.pos) if self.steps else None,
                "inputs": [], "unchanged": [], "externals": [], "causes": [], "note": ""}
        seen.add((c.tag, c.pos))
        if c.source == "outside" and self.tags is not None and c.tag in self.tags \
                and self.tags[c.tag].location.area == "I":
            node["note"] = f"read from the input image ({self.tags[c.tag].address})"
            return node
        if c.source != "network":
            node["note"] = {
                "hmi write": "written from the HMI (queued write applied at the start of the cycle)",
                "modify": "modified from a watch table (one-off write)",
                "force": "forced",
                "startup": "set during STARTUP",
                "outside": "changed outside the traced networks: the input image, a communication "
                           "result, or an instruction's own memory",
            }[c.source]
            return node
        net = rec["networks"][k]
        prev_pos = self._previous_run(c.network, c.pos)
        for t, v in net.get("r", {}).items():
            # compared with what the tag held when the network last ran, read or not
            was = self._as_read(t, prev_pos) if prev_pos is not None else MISSING
            entry = {"tag": t, "value": v, "before": None if was is MISSING else was}
            (node["unchanged"] if was is not MISSING and was == v else node["inputs"]).append(entry)
        prev = self.records[prev_pos[0]]["networks"][prev_pos[1]] if prev_pos is not None else {}
        prev_x = {key: res for key, res in prev.get("x", [])}
        for key, res in net.get("x", []):
            if prev_x.get(key, MISSING) != res:
                node["externals"].append({"key": key, "result": res})
        if not node["inputs"] and not node["externals"]:
            node["note"] = (f"no input of network {c.network} changed since it last ran: its own "
                            "state (a timer, an edge, a counter) made the change")
        if depth > 0:
            for entry in node["inputs"]:
                cause = self.last_change(entry["tag"], c.pos, before_writes=True)
                if cause is not None and (cause.tag, cause.pos) not in seen:
                    node["causes"].append(self._explain(cause, depth - 1, seen))
        return node

    def _previous_run(self, network, pos: Pos) -> Pos | None:
        positions = self._by_network.get(network, [])
        i = bisect_left(positions, pos) - 1
        return positions[i] if i >= 0 else None

    def _as_read(self, tag: str, pos: Pos) -> Any:
        """The value the network at `pos` saw for `tag` (before its own writes)."""
        c = self.last_change(tag, pos, before_writes=True)
        return c.new if c is not None else self._initial(tag)
