"""Start and stop the doors: the communication process, the image it reads, the writes it sends.

`CommServers(cpu, config, s7=..., opcua=...).start()` puts an `ImageWriter` on the
CPU's cycle-end hooks and spawns the communication process, which serves S7 and OPC
UA from that image. A client's write passes the access rules there and comes back
over a pipe; the bridge thread here hands it to `cpu.queue_writes`, so it lands at
the start of the next cycle (and so in the trace), and records it in the audit log,
written or refused. The lab conduit (`lab=True`) has no write path: its process gets
no write channel and the bridge has no write handler.

The process is spawned, not forked: the CPU's process has threads (the drive, the
HMI) that a fork would copy half-way. If the CPU's process dies, the pipe closes and
the communication process stops by itself.
"""
from __future__ import annotations

import asyncio
import concurrent.futures
import itertools
import logging
import multiprocessing
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from plc.comm.access import AccessRules, Write
from plc.comm.audit import AuditLog
from plc.comm.config import CommConfig
from plc.comm.image import ImageReader, ImageWriter, Layout
from plc.errors import PLCError
from plc.tags import Tag, TagTable

START_TIMEOUT_S = 300.0
"""How long a door process that is still alive may take to come up. Bringing up the OPC UA address space costs
seconds of CPU, many more on a loaded machine: a live process is waited for, a dead one is reported at once."""
WRITE_TIMEOUT_S = 5.0


class CommError(PLCError):
    """The communication process could not start (a port taken, a certificate unreadable, ...)."""


@dataclass(frozen=True)
class DoorSpec:
    """Everything the communication process needs, sent to it once (picklable)."""

    shm_name: str
    layout: Layout
    tags: tuple[Tag, ...]
    data_blocks: dict[int, int]
    tags_file: str
    config: CommConfig
    s7: tuple[str, int] | None
    opcua: tuple[str, int] | None
    lab: bool
    state: Path


@dataclass
class CommServers:
    """The doors of one CPU. `endpoints` (after `start`): {"s7": (host, port), "opcua": url}."""

    cpu: Any
    config: CommConfig = field(default_factory=CommConfig)
    s7: tuple[str, int] | None = None
    opcua: tuple[str, int] | None = None
    lab: bool = False
    state: Path = Path("camdrum-out/comm")
    audit: Callable[[dict], None] | None = None
    endpoints: dict[str, Any] = field(default_factory=dict, init=False)

    def __post_init__(self) -> None:
        self._audit = self.audit or AuditLog(Path(self.state) / "audit.jsonl").append
        self._writer: ImageWriter | None = None
        self._proc = None
        self._conn = None
        self._send_lock = threading.Lock()
        self._bridge: threading.Thread | None = None
        self._stopping = threading.Event()

    def start(self, timeout_s: float = START_TIMEOUT_S) -> "CommServers":
        if self.s7 is None and self.opcua is None:
            raise CommError("no door asked for: give an S7 or an OPC UA address")
        # Port 0 is a free port chosen here and bound in the child: another process may take it in between,
        # so a door that cannot listen on a port of our choosing is tried again on fresh ones.
        chosen = (self.s7 is not None and not self.s7[1]) or (self.opcua is not None and not self.opcua[1])
        attempts = 3 if chosen else 1
        for attempt in range(1, attempts + 1):
            try:
                return self._start_once(timeout_s)
            except CommError as exc:
                if attempt == attempts or "cannot listen" not in str(exc):
                    raise
        return self

    def _start_once(self, timeout_s: float) -> "CommServers":
        s7 = self.s7 and (self.s7[0], self.s7[1] or _free_port(self.s7[0]))
        ua = self.opcua and (self.opcua[0], self.opcua[1] or _free_port(self.opcua[0]))
        self._stopping.clear()
        self._writer = ImageWriter(self.cpu)
        self.cpu.cycle_end_hooks.append(self._writer.publish)
        tags = self.cpu.tags
        spec = DoorSpec(self._writer.name, self._writer.layout, tuple(tags), dict(tags.data_blocks), tags.file,
                        self.config, s7, ua, self.lab, Path(self.state).resolve())
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(target=child_main, args=(spec, child), name="camdrum-comm", daemon=True)
        self._proc.start()
        child.close()
        reply = self._await_ready(timeout_s)
        if reply[0] != "ready":
            self.stop()
            raise CommError(f"communication: {reply[1]}")
        self.endpoints = reply[1]
        self._bridge = threading.Thread(target=self._serve_bridge, name="comm-bridge", daemon=True)
        self._bridge.start()
        return self

    def _await_ready(self, timeout_s: float) -> tuple:
        deadline = time.monotonic() + timeout_s
        try:
            while not self._conn.poll(0.5):
                if not self._proc.is_alive():
                    return ("failed", f"the communication process ended while starting (exit {self._proc.exitcode})")
                if time.monotonic() > deadline:
                    return ("failed", f"did not start within {timeout_s:g} s")
            return self._conn.recv()
        except EOFError:
            return ("failed", "the communication process ended while starting")

    def stop(self) -> None:
        self._stopping.set()
        if self._proc is not None:
            try:
                with self._send_lock:
                    self._conn.send(("stop",))
            except (OSError, ValueError):
                pass
            self._proc.join(timeout=10)
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join(timeout=5)
            self._proc = None
        if self._bridge is not None:
            self._bridge.join(timeout=5)
            self._bridge = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
        if self._writer is not None:
            if self._writer.publish in self.cpu.cycle_end_hooks:
                self.cpu.cycle_end_hooks.remove(self._writer.publish)
            self._writer.close()
            self._writer = None

    def __enter__(self) -> "CommServers":
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- the bridge: the communication process's messages, in the CPU's process ----

    def _serve_bridge(self) -> None:
        conn = self._conn
        while not self._stopping.is_set():
            try:
                if not conn.poll(0.2):
                    continue
                message = conn.recv()
            except (EOFError, OSError):
                return
            kind = message[0]
            if kind == "write" and not self.lab:
                _, ref, via, who, writes = message
                failure = self._apply(via, who, writes)
                with self._send_lock:
                    conn.send(("done", ref, failure))
            elif kind == "refused":
                _, via, who, target, requested, reason = message
                self._audit({"t_ns": time.time_ns(), "via": via, **who, "tag": target, "requested": requested,
                             "result": "refused", "reason": reason})

    def _apply(self, via: str, who: dict, writes: list[tuple[str, Any, Any]]) -> str | None:
        failure = None
        try:
            self.cpu.queue_writes([(tag, value) for tag, value, _ in writes])
        except (PLCError, ValueError, KeyError) as exc:      # the CPU checks again: defence in depth
            failure = str(exc)
        t = time.time_ns()
        for tag, value, old in writes:
            record = {"t_ns": t, "via": via, **who, "tag": tag, "old": old, "new": value,
                      "result": "written" if failure is None else "refused"}
            if failure is not None:
                record["reason"] = failure
            self._audit(record)
        return failure


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


# -- the communication process ----------------------------------------------------

class Channel:
    """The communication process's end of the pipe: writes to the CPU, refusals to the audit log."""

    def __init__(self, conn: Any, on_stop: Callable[[], None]) -> None:
        self._conn, self._on_stop = conn, on_stop
        self._lock = threading.Lock()
        self._refs = itertools.count(1)
        self._pending: dict[int, concurrent.futures.Future] = {}
        threading.Thread(target=self._receive, name="comm-channel", daemon=True).start()

    def send(self, message: tuple) -> None:
        with self._lock:
            self._conn.send(message)

    def _future(self, via: str, who: dict, writes: list[Write]) -> concurrent.futures.Future:
        ref = next(self._refs)
        future = self._pending[ref] = concurrent.futures.Future()
        self.send(("write", ref, via, who, [(w.tag, w.value, w.old) for w in writes]))
        return future

    def submit(self, via: str, who: dict, writes: list[Write]) -> str | None:
        """Queue `writes` in the CPU; None once queued, else why the CPU refused them."""
        try:
            return self._future(via, who, writes).result(WRITE_TIMEOUT_S)
        except concurrent.futures.TimeoutError:
            return "the CPU did not answer"

    async def submit_async(self, via: str, who: dict, writes: list[Write]) -> str | None:
        try:
            return await asyncio.wait_for(asyncio.wrap_future(self._future(via, who, writes)), WRITE_TIMEOUT_S)
        except asyncio.TimeoutError:
            return "the CPU did not answer"

    def refused(self, via: str, who: dict, target: str, requested: Any, reason: str) -> None:
        self.send(("refused", via, who, target, requested, reason))

    def _receive(self) -> None:
        while True:
            try:
                message = self._conn.recv()
            except (EOFError, OSError):
                break
            if message[0] == "done":
                future = self._pending.pop(message[1], None)
                if future is not None:
                    future.set_result(message[2])
            elif message[0] == "stop":
                break
        self._on_stop()


def child_main(spec: DoorSpec, conn: Any) -> None:
    """The communication process: serve until the CPU's process says stop or goes away."""
    logging.basicConfig(level=logging.WARNING, stream=sys.stderr, format="camdrum comm: %(message)s")
    for noisy in ("asyncua", "snap7"):
        logging.getLogger(noisy).setLevel(logging.ERROR)
    # its one error, a port it cannot listen on, comes back to the command as a message
    logging.getLogger("asyncua.server.server").setLevel(logging.CRITICAL)
    try:
        asyncio.run(_serve(spec, conn))
    except KeyboardInterrupt:
        pass


async def _serve(spec: DoorSpec, conn: Any) -> None:
    loop = asyncio.get_running_loop()
    stop = asyncio.Event()
    image = ImageReader(spec.shm_name, spec.layout)
    tags = TagTable(list(spec.tags), spec.data_blocks, spec.tags_file)
    channel = Channel(conn, lambda: loop.call_soon_threadsafe(stop.set))
    writes = None if spec.lab else channel
    s7 = ua = None
    endpoints: dict[str, Any] = {}
    try:
        if spec.s7 is not None:
            from plc.comm.s7 import S7Server
            rules = AccessRules(tags, spec.config, read_only=spec.lab or spec.config.s7.read_only)
            s7 = S7Server(image, rules, spec.config.s7.put_get, writes, spec.config.opcua.plc_name)
            try:
                s7.start_to(*spec.s7)
            except Exception as exc:
                raise CommError(_listen_error("S7", spec.s7, exc)) from None
            endpoints["s7"] = spec.s7
        if spec.opcua is not None:
            from plc.comm.opcua import OpcUaDoor
            ua = OpcUaDoor(image, tags, AccessRules(tags, spec.config, read_only=spec.lab), spec.config,
                           *spec.opcua, spec.state, writes, spec.lab)
            try:
                await ua.start()
            except OSError as exc:
                raise CommError(_listen_error("OPC UA", spec.opcua, exc)) from None
            endpoints["opcua"] = ua.url
    except Exception as exc:
        channel.send(("failed", str(exc)))
        if s7 is not None:
            s7.stop()
        return
    channel.send(("ready", endpoints))
    await stop.wait()
    if ua is not None:
        await ua.stop()
    if s7 is not None:
        s7.stop()
    image.close()


def _listen_error(door: str, where: tuple[str, int], exc: Exception) -> str:
    text = f"{door}: cannot listen on {where[0]}:{where[1]}: {exc}"
    if where[1] < 1024:
        text += " (ports below 1024 need root; use an unprivileged port such as 1102 for S7 or 4840 for OPC UA)"
    return text
