"""Scan traces as JSON Lines: one header line, then one line per STARTUP, scan and STOP.

A scan line holds::

    {"kind": "scan", "scan": 17, "t_ns": ..., "cycle_ns": ...,
     "inputs":  {"0": "00ff..."},   # input image as read from the driver, changed 16-byte blocks
     "outputs": {"0": "01..."},     # output image as written to the driver, changed blocks
     "writes":  [["Speed_Set", 25]],          # queued HMI writes applied this cycle
     "modifies": [["%M5.0", true]], "forces": {"%I0.0": true},
     "networks": [{"n": 3, "r": {"Busy": false}, "w": {"Req": true}, "x": [["mb", {...}]]}],
     "changed": {"Req": true},                 # every tag whose value changed this cycle
     "events": [{"kind": "time_error", ...}]}

Empty fields are left out. Each line is flushed as it is written, so a killed
process loses at most the scan in progress. Byte strings in external results are
written as ``{"$bytes": "hex"}`` and come back as `bytes`.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

from plc.errors import ReplayError
from plc.memory import Memory
from plc.tags import TagTable

BLOCK = 16
FORMAT = "camdrum-trace/1"
_ENCODER = json.JSONEncoder(separators=(",", ":"), check_circular=False)


def encode(value: Any) -> Any:
    """JSON-ready form of an external result or a tag value."""
    if isinstance(value, (bytes, bytearray)):
        return {"$bytes": bytes(value).hex()}
    if isinstance(value, (list, tuple)):
        return [encode(v) for v in value]
    if isinstance(value, dict):
        return {str(k): encode(v) for k, v in value.items()}
    return value


def decode(value: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {"$bytes"}:
            return bytes.fromhex(value["$bytes"])
        return {k: decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode(v) for v in value]
    return value


class TraceWriter:
    """Writes records to a file (path) or a text stream, or keeps them in `records` (sink=None)."""

    def __init__(self, sink: str | Path | IO[str] | None = None) -> None:
        self.records: list[dict[str, Any]] | None = None
        self._own = isinstance(sink, (str, Path))
        if sink is None:
            self.records, self._out = [], None
        elif self._own:
            self._out = open(sink, "w", encoding="utf-8")
        else:
            self._out = sink

    def write(self, record: dict[str, Any]) -> None:
        if self._out is None:
            self.records.append(json.loads(json.dumps(record)))
            return
        self._out.write(_ENCODER.encode(record) + "\n")
        self._out.flush()

    def close(self) -> None:
        if self._own and self._out is not None:
            self._out.close()

    def __enter__(self) -> "TraceWriter":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_trace(path: str | Path) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The header and the records of a trace file; a torn last line (killed writer) is dropped."""
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    records = []
    for number, line in enumerate(lines, 1):
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError:
            if number == len(lines):
                break
            raise ReplayError(f"{path}:{number}: not a JSON trace record") from None
    return split_header(records, str(path))


def split_header(records: list[dict[str, Any]], source: str) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    if not records or records[0].get("kind") != "header":
        raise ReplayError(f"{source}: a trace starts with a header line")
    if records[0].get("format") != FORMAT:
        raise ReplayError(f"{source}: format {records[0].get('format')!r}, expected {FORMAT}")
    return records[0], records[1:]


def diff_blocks(old: bytes, new: bytes) -> dict[str, str]:
    """The 16-byte blocks of `new` that differ from `old`, as {offset: hex}."""
    if old == new:
        return {}
    return {str(o): new[o:o + BLOCK].hex() for o in range(0, len(new), BLOCK)
            if old[o:o + BLOCK] != new[o:o + BLOCK]}


def apply_blocks(image: bytearray, blocks: dict[str, str]) -> None:
    for offset, data in blocks.items():
        o = int(offset)
        image[o:o + len(data) // 2] = bytes.fromhex(data)


class Recorder:
    """Turns what the CPU did in a cycle into one trace record, and tracks changed tags."""

    def __init__(self, writer: TraceWriter, tags: TagTable, memory: Memory) -> None:
        self.writer = writer
        self.started = False
        self._memory = memory
        self._inputs = bytes(len(memory.areas["I"]))
        self._outputs = bytes(len(memory.areas["Q"]))
        self._seen = memory.snapshot()
        # per area, the blocks that hold tags, and per block the tags in it
        self._blocks: dict[str, dict[int, list[tuple[str, Any]]]] = {}
        for tag in tags:
            a = tag.location
            acc = memory.accessor(a, tag.type, tag.name)
            for block in {b // BLOCK for b in a.bytes_span()}:
                self._blocks.setdefault(a.key, {}).setdefault(block, []).append((tag.name, acc.get))
        self._values = {name: get() for blocks in self._blocks.values()
                        for entries in blocks.values() for name, get in entries}

    def header(self, info: dict[str, Any]) -> None:
        self.started = True
        self.writer.write({"kind": "header", "format": FORMAT, **info})

    def startup(self, t_ns: int, networks: list[dict[str, Any]], error: str | None = None) -> None:
        self._inputs = bytes(len(self._inputs))
        self._outputs = bytes(len(self._outputs))
        self.writer.write(_compact({"kind": "startup", "t_ns": t_ns, "networks": networks,
                                    "changed": self._changed(), "error": error}))

    def stop(self, t_ns: int, reason: str) -> None:
        self.writer.write({"kind": "stop", "t_ns": t_ns, "reason": reason,
                           "outputs": diff_blocks(self._outputs, bytes(self._memory.areas["Q"]))})
        self._outputs = bytes(self._memory.areas["Q"])

    def scan(self, n: int, t_ns: int, cycle_ns: int, inputs: bytes, outputs: bytes,
             writes: list, modifies: list, forces: dict, networks: list, events: list,
             error: str | None = None) -> None:
        record = {"kind": "scan", "scan": n, "t_ns": t_ns, "cycle_ns": cycle_ns,
                  "inputs": diff_blocks(self._inputs, inputs),
                  "outputs": diff_blocks(self._outputs, outputs),
                  "writes": writes, "modifies": modifies, "forces": forces,
                  "networks": networks, "changed": self._changed(),
                  "events": events,
                  "error": error}
        self._inputs, self._outputs = inputs, outputs
        self.writer.write(_compact(record))

    def _changed(self) -> dict[str, Any]:
        changed: dict[str, Any] = {}
        for key, blocks in self._blocks.items():
            buf, seen = self._memory.areas[key], self._seen[key]
            if buf == seen:
                continue
            values = self._values
            for block, entries in blocks.items():
                o = block * BLOCK
                if buf[o:o + BLOCK] != seen[o:o + BLOCK]:
                    for name, get in entries:
                        v, old = get(), values[name]
                        if v != old and (v == v or old == old):     # NaN stays NaN: no change
                            changed[name] = values[name] = v
            self._seen[key] = bytes(buf)
        return changed


def _compact(record: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in record.items() if v not in ({}, [], None) or k == "kind"}
