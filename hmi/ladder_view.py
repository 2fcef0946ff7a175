"""The networks as LAD with their program status: in the training replay, and read-only on the live HMI.

Replay (`ReplayLadder`): the trace holds, per network run, the tags it read and
wrote and its Modbus results, but not its boxes' instance data. So the network
being viewed is re-run, on fresh instances, over its own recorded runs since a
little before the longest time any of its boxes remembers (`horizon_ns`: a timer's
PT, a Modbus request's retries), reading what those runs read; the last run is the
scan being viewed, and its power flow and box values are what is drawn. The "why"
query draws the network that made a change, at the scan it made it, with the
contacts framed whose tags changed since its previous run in the rungs that lead
to the changed tag.

Live (`LiveLadder`): the running networks' own instances, looked at (never
called) at the end of a cycle, in the CPU's thread, through a cycle-end hook, so
a view never sees half a scan.
"""
from __future__ import annotations

import asyncio
from typing import Any

from plc.ladder import LadderNetwork
from plc.ladder.elements import Box, operand_kind, walk
from plc.ladder.status import Overlay, Status, evaluate, fresh_instances, horizon_ns
from plc.ladder.svg import render_network
from plc.trace import decode


class _RecordedRun:
    """The scan context of one recorded run of a network: its values, time and Modbus results."""

    def __init__(self, replay, pos, record: dict, entry: dict) -> None:
        from hmi.replay import MISSING

        self._replay, self._before = replay, (pos[0], pos[1] - 1)
        self._missing = MISSING
        self._reads, self._written = entry.get("r", {}), entry.get("w", {})
        self.writes: dict[str, Any] = {}
        self._x: dict[str, list] = {}
        for key, result in entry.get("x", []):
            self._x.setdefault(key, []).append(decode(result))
        self.now_ns = record.get("t_ns", 0)
        self.now_ms = self.now_ns // 1_000_000
        self.first_scan = self.initial_call = record.get("scan") == 1
        self.event = None

    def __getitem__(self, name: str) -> Any:
        if name in self.writes:
            return self.writes[name]
        if name in self._reads and name not in self._written:
            return self._reads[name]                # read, and not written: what it held before the network
        v = self._replay.value(name, self._before)
        if v is self._missing:
            v = self._reads.get(name, 0)
        return v

    def __setitem__(self, name: str, value: Any) -> None:
        self.writes[name] = value

    def external(self, key: str, poll):
        results = self._x.get(key)
        return results.pop(0) if results else None

    def stop(self, reason: str) -> None:
        pass


def ladder_networks(program) -> dict[Any, LadderNetwork]:
    return {n.number: n for n in program.networks if isinstance(n, LadderNetwork)}


def deciding(net: LadderNetwork, tag: str, changed: set[str]) -> list[str]:
    """Ids of the elements that decided a change of `tag`: in the rungs that lead to it (through the
    network's locals), the contacts and compares whose tags changed since the network last ran, and
    the coil or box that wrote it. A change no input explains (a timer ran out) frames the boxes."""
    writes = {}
    for k, rung in enumerate(net.rungs):
        for el in walk(rung):
            outs = list(el.outs.values()) if isinstance(el, Box) else [getattr(el, "op", None)] \
                if el.kind == "coil" else []
            for op in outs:
                writes.setdefault(op, set()).add(k)
    wanted, todo = set(), [tag]
    while todo:
        op = todo.pop()
        for k in writes.get(op, ()):
            if k in wanted:
                continue
            wanted.add(k)
            for el in walk(net.rungs[k]):
                todo += [x for x in el.operands() if operand_kind(x) == "local"]
    ids, boxes, decided = [], [], False
    for k in sorted(wanted):
        for el in walk(net.rungs[k]):
            ops = {str(x) for x in el.operands() if operand_kind(x) in ("tag", "indexed")}
            if el.kind in ("contact", "compare") and ops & changed:
                ids.append(el.id)
                decided = True
            elif isinstance(el, Box):
                if ops & changed:
                    ids.append(el.id)
                    decided = True
                elif el.stateful:
                    boxes.append(el.id)
                if tag in el.outs.values():
                    ids.append(el.id)
            elif el.kind == "coil" and getattr(el, "op", None) == tag:
                ids.append(el.id)
    return ids if decided else ids + boxes


class ReplayLadder:
    """LAD views of a replay's networks: `program` supplies the declarations (any test program will do)."""

    def __init__(self, replay, program, tags=None) -> None:
        self.replay, self.tags = replay, tags if tags is not None else replay.tags
        self.networks = ladder_networks(program)

    def status(self, pos) -> tuple[LadderNetwork | None, Status | None, dict]:
        """The network at `pos` and its status at that run, with the record."""
        replay = self.replay
        pos = replay.clamp(pos)
        record = replay.record(pos[0])
        n = record["networks"][pos[1]]["n"]
        net = self.networks.get(n)
        if net is None:
            return None, None, record
        runs, p = [pos], pos
        since = record.get("t_ns", 0) - horizon_ns(net) - 2 * (record.get("cycle_ns") or 0)
        while True:
            p = replay._previous_run(n, p)
            if p is None:
                break
            runs.append(p)
            if len(runs) > 3 and replay.record(p[0]).get("t_ns", 0) < since:
                break
        instances, statics = fresh_instances(net), [False] * len(net.statics)
        status = None
        for p in reversed(runs):
            rec = replay.record(p[0])
            status = evaluate(net, _RecordedRun(replay, p, rec, rec["networks"][p[1]]), instances, statics,
                              execute=True)
        return net, status, record

    def view(self, pos, why: str | None = None) -> dict:
        """The SVG of the network at `pos` (or, with `why`, of the change that gave `why` its value)."""
        node = None
        if why:
            node = self.replay.why(why, self.replay.clamp(pos), depth=0)
            if node is None:
                return {"error": f"{why!r} has not changed up to this step"}
            if node.get("source") != "network":
                return {"error": f"{why} was not changed by a network ({node.get('note') or node.get('source')})",
                        "why": node}
            pos = tuple(node["pos"])
        net, status, record = self.status(pos)
        if net is None:
            return {"error": "this network is not declared as ladder rungs"}
        highlight = deciding(net, why, {i["tag"] for i in node["inputs"]}) if node else []
        forced = set(record.get("forces", {}))
        return {"network": net.number, "title": net.title, "pos": list(self.replay.clamp(pos)),
                "svg": render_network(net, self.tags, status, highlight, forced),
                "highlight": highlight, "error": status.error if status else None,
                "why": node}


class LiveLadder:
    """Read-only LAD views of a running CPU's networks, taken at the end of a cycle."""

    def __init__(self, cpu) -> None:
        self.cpu = cpu
        self.networks = ladder_networks(cpu.program)
        self._wanted: list[tuple[LadderNetwork, asyncio.AbstractEventLoop, asyncio.Future]] = []
        cpu.cycle_end_hooks.append(self._cycle_end)

    def _look(self, net: LadderNetwork) -> Status:
        cpu = self.cpu
        return evaluate(net, Overlay(cpu.read, cpu.now_ns))

    def _cycle_end(self) -> None:
        if not self._wanted:
            return
        wanted, self._wanted = self._wanted, []
        for net, loop, fut in wanted:
            status = self._look(net)
            loop.call_soon_threadsafe(lambda f=fut, s=status: f.done() or f.set_result(s))

    async def view(self, number: int, timeout_s: float = 1.0) -> dict:
        net = self.networks.get(number)
        if net is None:
            return {"error": f"no ladder network {number}; networks {', '.join(map(str, self.networks))}"}
        loop = asyncio.get_running_loop()
        fut = loop.create_future()
        self._wanted.append((net, loop, fut))
        try:
            status = await asyncio.wait_for(fut, timeout_s)
        except asyncio.TimeoutError:             # the CPU is not cycling (STOP): nothing changes, look now
            status = self._look(net)
        forced = set(self.cpu.forces)
        return {"network": net.number, "title": net.title, "scan": self.cpu.scan_count, "mode": self.cpu.mode,
                "svg": render_network(net, self.cpu.tags, status, (), forced), "error": status.error}

    def index(self) -> list[list]:
        return [[n.number, n.title] for n in self.networks.values()]


def add_live_routes(app, link, session_of, static) -> None:
    """``/lad`` (the page) and ``/api/lad?n=N`` (one network's drawing and status) for logged-in users.

    Read-only whatever the role and in the lab view too: nothing here writes. Only a live
    PLC (a link with a session) has networks to show; a trace's lab view answers 404.
    """
    from aiohttp import web

    session = getattr(link, "session", None)
    live = LiveLadder(session.cpu) if session is not None else None

    async def page(request):
        if session_of(request) is None:
            raise web.HTTPFound("/")
        return web.FileResponse(static / "lad.html")

    async def view(request):
        if session_of(request) is None:
            return web.json_response({"ok": False, "message": "not logged in"}, status=401)
        if live is None:
            return web.json_response({"error": "no live program behind this HMI"}, status=404)
        raw = request.query.get("n", "1")
        try:
            number = int(raw)
        except ValueError:
            return web.json_response({"error": f"n: expected a network number, got {raw!r}"}, status=400)
        body = await live.view(number)
        return web.json_response({**body, "networks": live.index()}, status=404 if "svg" not in body else 200)

    app.router.add_get("/lad", page)
    app.router.add_get("/api/lad", view)
