"""`camdrum bench comm`: what the communication doors cost and how fast they answer.

1. `scan_us_median_plain` / `scan_us_median_served`: the runtime bench's synthetic
   program (29 networks) scanned flat out in virtual time, with no doors, then with
   both doors serving five busy clients in their own processes (three python-snap7
   clients reading 100 bytes and a three-item read in a loop, two asyncua clients
   subscribed to every tag at 100 ms and reading in a loop); the ratio's goal is <= 1.1.
2. `s7_read_100B_ms_p50`: python-snap7 reading 100 bytes of M, round trip on localhost
   (goal <= 2 ms); `opcua_read_ms_p50`: asyncua reading one value over
   Basic256Sha256 SignAndEncrypt (the default), and `opcua_read_ms_p50_none` without security.
3. `opcua_sub_latency_ms_p99`: a tag changes in the CPU (10 ms cycle, real time) until an
   asyncua subscriber at 100 ms sampling and publishing is told (goal <= one cycle + the
   sampling interval, 110 ms).
4. `tshark_malformed`: replies that Wireshark's dissectors call malformed or unknown, over a
   loopback capture (on the round trips' doors, after them) of every request the doors support (`wire.exercise_s7`, python-snap7;
   `wire.exercise_opcua`, asyncua) out of `tshark_replies` (goal 0); null, with
   `tshark_note` saying why, where dumpcap or tshark cannot run.
"""
from __future__ import annotations

import argparse
import asyncio
import logging
import multiprocessing
import statistics
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from plc.bench import print_figures, synthetic_program, synthetic_tags
from plc.clock import RealClock, VirtualClock
from plc.comm import wire
from plc.comm.config import CommConfig
from plc.comm.servers import CommServers
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.io import MemoryIO
from plc.program import Network, Program
from plc.tags import Tag, TagTable

TARGETS = {"scan_ratio_served_plain": 1.1, "s7_read_100B_ms_p50": 2.0, "opcua_sub_latency_ms_p99": 110.0,
           "tshark_malformed": 0}
BENCH_CONFIG = {"s7": {"put_get": True}, "opcua": {"security": ["None", "Basic256Sha256_SignAndEncrypt"]}}
CLIENT_URI = "urn:camdrum:bench-client"


def _p(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


# -- 1. the scan's cost --------------------------------------------------------------------

def _scan_us(cpu: CPU, io: MemoryIO, scans: int) -> list[float]:
    times, clock = [], time.perf_counter_ns
    for k in range(scans):
        io.inputs[0] = (k // 10) & 0xFF
        t = clock()
        cpu.scan()
        times.append((clock() - t) / 1e3)
    return times


def scan_cost(state: Path, scans: int, load_s: float) -> dict[str, Any]:
    io = MemoryIO()
    cpu = CPU(synthetic_program(), synthetic_tags(), io, VirtualClock(10_000_000), CPUConfig())
    cpu.startup()
    _scan_us(cpu, io, 2000)                                          # warm up
    plain = _scan_us(cpu, io, scans)
    with CommServers(cpu, CommConfig.model_validate(BENCH_CONFIG), s7=("127.0.0.1", 0), opcua=("127.0.0.1", 0),
                     state=state) as servers:
        ctx = multiprocessing.get_context("spawn")
        stop, counts = ctx.Event(), ctx.Queue()
        clients = [ctx.Process(target=_busy_s7, args=(servers.endpoints["s7"][1], stop, counts), daemon=True)
                   for _ in range(3)]
        clients += [ctx.Process(target=_busy_opcua, args=(servers.endpoints["opcua"], stop, counts), daemon=True)
                    for _ in range(2)]
        for c in clients:
            c.start()
        time.sleep(load_s)                                           # let them connect and get busy
        t0 = time.perf_counter()
        served = _scan_us(cpu, io, scans)
        while time.perf_counter() - t0 < load_s:                     # keep scanning while they work
            served += _scan_us(cpu, io, 500)
        stop.set()
        requests = sum(counts.get(timeout=30) for _ in clients)
        elapsed = time.perf_counter() - t0
        for c in clients:
            c.join(timeout=10)
    plain += _scan_us(cpu, io, scans)                                # and again without them
    median_plain, median_served = statistics.median(plain), statistics.median(served)
    return {"scan_us_median_plain": round(median_plain, 2), "scan_us_median_served": round(median_served, 2),
            "scan_ratio_served_plain": round(median_served / median_plain, 3),
            "busy_clients": len(clients), "busy_client_requests_per_s": round(requests / elapsed)}


def _busy_s7(port: int, stop: Any, counts: Any) -> None:
    import snap7
    from snap7.type import Area

    c = snap7.Client()
    c.connect("127.0.0.1", 0, 1, port)
    c.use_optimizer = False
    n = 0
    items = [{"area": Area.MK, "start": 100, "size": 4}, {"area": Area.PE, "start": 0, "size": 2},
             {"area": Area.PA, "start": 0, "size": 4}]
    while not stop.is_set():
        c.read_area(Area.MK, 0, 0, 100)
        c.read_multi_vars(items)
        n += 2
    c.disconnect()
    counts.put(n)


def _busy_opcua(url: str, stop: Any, counts: Any) -> None:
    from asyncua import Client, ua

    logging.getLogger("asyncua").setLevel(logging.ERROR)

    async def run() -> int:
        async with Client(url) as client:
            plc = await client.nodes.objects.get_child([f"{await client.get_namespace_index(_NS)}:PLC_1"])
            nodes = [n for folder in await plc.get_children() for n in await folder.get_children()
                     if await n.read_node_class() == ua.NodeClass.Variable]
            sub = await client.create_subscription(100, _Sink())
            await sub.subscribe_data_change(nodes, sampling_interval=100)
            n = 0
            while not stop.is_set():
                await nodes[n % len(nodes)].read_value()
                n += 1
            return n
    counts.put(asyncio.run(run()))


_NS = "http://www.siemens.com/simatic-s7-opcua"


class _Sink:
    def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
        pass


# -- 2. round trips ------------------------------------------------------------------------

def round_trips(state: Path, reads: int) -> dict[str, Any]:
    import snap7
    from snap7.type import Area

    cpu = CPU(synthetic_program(), synthetic_tags(), MemoryIO(), RealClock(), CPUConfig(min_cycle_ms=10))
    runner = _Runner(cpu)
    cert, key = _client_certificate(state)
    with CommServers(cpu, CommConfig.model_validate(BENCH_CONFIG), s7=("127.0.0.1", 0), opcua=("127.0.0.1", 0),
                     state=state) as servers, runner:
        c = snap7.Client()
        c.connect("127.0.0.1", 0, 1, servers.endpoints["s7"][1])
        s7 = []
        for _ in range(reads):
            t = time.perf_counter_ns()
            c.read_area(Area.MK, 0, 0, 100)
            s7.append((time.perf_counter_ns() - t) / 1e6)
        c.disconnect()
        secure = asyncio.run(_opcua_reads(servers.endpoints["opcua"], reads, cert, key))
        plain = asyncio.run(_opcua_reads(servers.endpoints["opcua"], reads, None, None))
        tag = next(t.name for t in cpu.tags.tags.values() if t.address.startswith("%M"))
        verdict = tshark_verdict(servers, f'ns=3;s="{tag}"')
    return {"s7_read_100B_ms_p50": round(statistics.median(s7), 3), "s7_read_100B_ms_p99": round(_p(s7, 0.99), 3),
            "opcua_read_ms_p50": round(statistics.median(secure), 3),
            "opcua_read_ms_p50_none": round(statistics.median(plain), 3), "round_trips": reads, **verdict}


async def _opcua_reads(url: str, reads: int, cert: Path | None, key: Path | None) -> list[float]:
    from asyncua import Client

    client = Client(url)
    client.application_uri = CLIENT_URI
    if cert is not None:
        await client.set_security_string(f"Basic256Sha256,SignAndEncrypt,{cert},{key}")
    async with client:
        node = client.get_node(f"ns={await client.get_namespace_index(_NS)};s=\"Count1\"")
        times = []
        for _ in range(reads):
            t = time.perf_counter_ns()
            await node.read_value()
            times.append((time.perf_counter_ns() - t) / 1e6)
        return times


# -- 3. subscription latency ---------------------------------------------------------------

class _Changer(Network):
    """Changes `Change` every seventh cycle, so changes fall anywhere in the publishing interval."""

    number, title = 1, "change a tag now and then"

    def __init__(self) -> None:
        self.scans = 0

    def run(self, s) -> None:
        self.scans += 1
        if self.scans % 7 == 0:
            s["Change"] = (s["Change"] + 1) % 30000


def subscription_latency(state: Path, seconds: float) -> dict[str, Any]:
    tags = TagTable([Tag(name="Change", address="%MW10", type="Int")], file="<bench>")
    cpu = CPU(Program([_Changer()]), tags, MemoryIO(), RealClock(), CPUConfig(min_cycle_ms=10))
    changed_at: dict[int, int] = {}
    last = [None]

    def note() -> None:                     # after the image is published: the change is visible now
        value = cpu.read("Change")
        if value != last[0]:
            last[0] = value
            changed_at[value] = time.monotonic_ns()
    with CommServers(cpu, CommConfig.model_validate(BENCH_CONFIG), opcua=("127.0.0.1", 0), state=state) as servers:
        cpu.cycle_end_hooks.append(note)
        with _Runner(cpu):
            arrivals = asyncio.run(_subscribe(servers.endpoints["opcua"], seconds))
    latencies = [(t - changed_at[v]) / 1e6 for v, t in arrivals if v in changed_at]
    return {"opcua_sub_latency_ms_p50": round(statistics.median(latencies), 1),
            "opcua_sub_latency_ms_p99": round(_p(latencies, 0.99), 1),
            "opcua_sub_latency_ms_max": round(max(latencies), 1), "sub_samples": len(latencies),
            "sub_sampling_ms": 100, "cycle_ms": 10}


async def _subscribe(url: str, seconds: float) -> list[tuple[int, int]]:
    from asyncua import Client

    arrivals: list[tuple[int, int]] = []

    class Handler:
        def datachange_notification(self, node: Any, val: Any, data: Any) -> None:
            arrivals.append((val, time.monotonic_ns()))
    async with Client(url) as client:
        node = client.get_node(f"ns={await client.get_namespace_index(_NS)};s=\"Change\"")
        sub = await client.create_subscription(100, Handler())
        await sub.subscribe_data_change(node, sampling_interval=100)
        await asyncio.sleep(seconds)
        await sub.delete()
    return arrivals[1:]                     # the first is the initial value, not a change


class _Runner:
    """Scan a CPU in real time in a thread while the block runs."""

    def __init__(self, cpu: CPU) -> None:
        self.cpu, self._stop = cpu, threading.Event()

    def __enter__(self) -> "_Runner":
        self.cpu.startup()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()
        return self

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.cpu.scan()

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=5)


def _client_certificate(state: Path) -> tuple[Path, Path]:
    """A client certificate for the bench, trusted by the server in `state`."""
    from asyncua.crypto import cert_gen, uacrypto
    from cryptography import x509
    from cryptography.x509.oid import ExtendedKeyUsageOID

    cert_path, key_path = state / "bench_client.der", state / "bench_client.pem"
    if not cert_path.exists():
        key = cert_gen.generate_private_key()
        cert = cert_gen.generate_self_signed_app_certificate(
            key, "camdrum bench client", {}, [x509.UniformResourceIdentifier(CLIENT_URI)],
            [ExtendedKeyUsageOID.CLIENT_AUTH], days=2)
        state.mkdir(parents=True, exist_ok=True)
        key_path.write_bytes(cert_gen.dump_private_key_as_pem(key))
        cert_path.write_bytes(uacrypto.der_from_x509(cert))
        trusted = state / "pki" / "trusted"
        trusted.mkdir(parents=True, exist_ok=True)
        (trusted / cert_path.name).write_bytes(cert_path.read_bytes())
    return cert_path, key_path


# -- 4. Wireshark's verdict ----------------------------------------------------------------

def tshark_verdict(servers: CommServers, node: str) -> dict[str, Any]:
    """Every supported request to `servers`, captured, and what Wireshark says of the replies."""
    why = wire.unavailable()
    if why:
        return {"tshark_malformed": None, "tshark_replies": 0, "tshark_note": why}
    s7, url = servers.endpoints["s7"][1], servers.endpoints["opcua"]
    ua = int(url.rsplit(":", 1)[1].strip("/"))
    with wire.capture([s7, ua]) as pcap:
        wire.exercise_s7(s7)
        wire.exercise_opcua(url, node, node)
    frames = wire.judge(pcap, s7=[s7], opcua=[ua])
    return {"tshark_malformed": sum(f.problem for f in frames), "tshark_replies": len(frames),
            "tshark_problems": [f"{f.number}: {f.info} {f.expert}".strip() for f in frames if f.problem][:10]}


def measure(quick: bool = False) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        state = Path(tmp)
        result = {**round_trips(state, 200 if quick else 1000),
                  **subscription_latency(state, 4 if quick else 15),
                  **scan_cost(state, 2000 if quick else 10000, 3 if quick else 8)}
    result["targets"] = TARGETS
    result["targets_met"] = {k: result[k] is not None and result[k] <= v for k, v in TARGETS.items()}
    return result


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="camdrum bench comm", description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    args = parser.parse_args(argv)
    logging.getLogger("asyncua").setLevel(logging.ERROR)     # its clients warn about session timeouts
    logging.getLogger("snap7").setLevel(logging.CRITICAL)    # it logs each refusal that tshark_verdict asks for
    print_figures(measure(args.quick), args.json)
    return 0
