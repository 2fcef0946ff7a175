"""A live soft-PLC with its communication doors, and the clients no one here wrote.

One CPU scans in real time (10 ms) in a thread, traced to memory, with a tiny program:
`Counter` counts every fifth scan (so a subscriber sees it move), `Echo_kmh` follows
`Setpoint_kmh`. Three sets of doors over it, each made once per session:
`doors` (PUT/GET on, OPC UA with None/Sign/SignAndEncrypt, users, a trusted client
certificate), `lab_doors` (the lab conduit) and `closed_doors` (PUT/GET off, the default).
"""
from __future__ import annotations

import json
import shutil
import subprocess
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from plc.clock import RealClock
from plc.comm.audit import AuditLog
from plc.comm.config import CommConfig, load_comm_config
from plc.comm.servers import CommServers
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.io import MemoryIO
from plc.program import Network, Program
from plc.tags import TagTable
from plc.trace import TraceWriter

NODE_DIR = Path(__file__).with_name("node")

TAGS_YAML = """\
data_blocks: {2: 16, 3: 8}
tags:
  - {name: Start_Button, address: '%M10.0', type: Bool, access: read-write, description: Start the program}
  - {name: Running, address: '%M10.1', type: Bool}
  - {name: Count_Limit, address: '%MD20', type: DInt, access: read-write, min: 0, max: 100000, unit: rev}
  - {name: Counter, address: '%MW30', type: Int, unit: rev}
  - {name: Pulse_Input, address: '%I0.0', type: Bool}
  - {name: Test_Input, address: '%I1.0', type: Bool, access: read-write}
  - {name: Relay, address: '%Q0.1', type: Bool}
  - {name: Test_Output, address: '%QB1', type: Byte, access: read-write}
  - {name: Setpoint_kmh, address: '%DB2.DBD0', type: Real, access: read-write, min: 0, max: 50, unit: km/h}
  - {name: Echo_kmh, address: '%DB2.DBD4', type: Real, unit: km/h}
  - {name: Step_Count, address: '%DB2.DBW8', type: Int, min: 0, max: 10}
  - {name: Secret, address: '%DB3.DBW0', type: Int, access: read-write}
"""

COMM_YAML = """\
s7: {put_get: true}
data_blocks:
  2: {name: Steps}
  3: {name: Hidden, optimised: true}
opcua:
  security: [None, Basic256Sha256_Sign, Basic256Sha256_SignAndEncrypt]
  users_file: users.yaml
  anonymous: true
"""


class Counting(Network):
    number, title = 1, "count every fifth scan; echo the set point"

    def __init__(self) -> None:
        self.scans = 0

    def run(self, s) -> None:
        self.scans += 1
        if self.scans % 5 == 0:
            s["Counter"] = (s["Counter"] + 1) % 30000
        s["Echo_kmh"] = s["Setpoint_kmh"]
        s["Running"] = s["Start_Button"]
        s["Step_Count"] = 3


@dataclass
class LivePLC:
    """The CPU scanning in its own thread; `audit` holds (scan count when queued, record)."""

    cpu: CPU
    trace: TraceWriter
    audit: list[tuple[int, dict]] = field(default_factory=list)
    _stop: threading.Event = field(default_factory=threading.Event)

    def start(self) -> None:
        self.cpu.startup()
        self._thread = threading.Thread(target=self._loop, name="test-plc", daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.cpu.scan()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)

    def wait_scans(self, n: int, timeout_s: float = 5.0) -> None:
        target = self.cpu.scan_count + n
        deadline = time.monotonic() + timeout_s
        while self.cpu.scan_count < target:
            assert time.monotonic() < deadline, "the CPU stopped scanning"
            time.sleep(0.002)

    def landed(self, tag: str) -> list[tuple[int, Any]]:
        """(scan, value) of each cycle whose start applied a queued write of `tag`."""
        return [(r["scan"], v) for r in list(self.trace.records) if r.get("kind") == "scan"
                for t, v in r.get("writes", []) if t == tag]

    def audited(self, since: int = 0, timeout_s: float = 5.0, **match: Any) -> list[tuple[int, dict]]:
        """Audit records from index `since` on that match; refusals arrive a moment after the reply."""
        deadline = time.monotonic() + timeout_s
        while True:
            found = [(scan, r) for scan, r in list(self.audit)[since:]
                     if all(r.get(k) == v for k, v in match.items())]
            if found or time.monotonic() > deadline:
                return found
            time.sleep(0.01)


@pytest.fixture(scope="session")
def comm_dir(tmp_path_factory) -> Path:
    """comm.yaml, a users file made the HMI's way, and client certificates (one trusted)."""
    from asyncua.crypto import cert_gen, uacrypto
    from cryptography import x509
    from cryptography.x509.oid import ExtendedKeyUsageOID

    from hmi.users import Role, add_user

    d = tmp_path_factory.mktemp("comm")
    (d / "comm.yaml").write_text(COMM_YAML)
    add_user(d / "users.yaml", "olle", Role.operator, "operator-pass")
    add_user(d / "users.yaml", "vera", Role.viewer, "viewer-pass")
    for name in ("client", "stranger"):
        key = cert_gen.generate_private_key()
        cert = cert_gen.generate_self_signed_app_certificate(
            key, f"camdrum test {name}", {}, [x509.UniformResourceIdentifier("urn:camdrum:test-client")],
            [ExtendedKeyUsageOID.CLIENT_AUTH], days=30)
        (d / f"{name}_key.pem").write_bytes(cert_gen.dump_private_key_as_pem(key))
        (d / f"{name}_cert.der").write_bytes(uacrypto.der_from_x509(cert))
        from cryptography.hazmat.primitives.serialization import Encoding
        (d / f"{name}_cert.pem").write_bytes(cert.public_bytes(Encoding.PEM))
    for state in ("state", "lab_state"):
        (d / state / "pki" / "trusted").mkdir(parents=True)
        shutil.copy(d / "client_cert.der", d / state / "pki" / "trusted" / "client_cert.der")
    return d


def _live_plc() -> LivePLC:
    tags = TagTable.from_text(TAGS_YAML, "comm-test-tags.yaml")
    trace = TraceWriter()
    cpu = CPU(Program([Counting()]), tags, MemoryIO(), RealClock(), CPUConfig(min_cycle_ms=10), trace=trace)
    return LivePLC(cpu, trace)


def _doors(plc: LivePLC, config: CommConfig, state: Path, **kw) -> CommServers:
    log = AuditLog(state / "audit.jsonl")

    def audit(record: dict) -> None:
        plc.audit.append((plc.cpu.scan_count, record))
        log.append(record)
    return CommServers(plc.cpu, config, state=state, audit=audit, **kw).start()


@pytest.fixture(scope="session")
def plc():
    live = _live_plc()
    live.start()
    yield live
    live.stop()


@pytest.fixture(scope="session")
def doors(plc, comm_dir):
    config = load_comm_config(comm_dir / "comm.yaml", set(plc.cpu.tags.data_blocks))
    servers = _doors(plc, config, comm_dir / "state", s7=("127.0.0.1", 0), opcua=("127.0.0.1", 0))
    yield servers
    servers.stop()


@pytest.fixture(scope="session")
def lab_doors(plc, comm_dir):
    config = load_comm_config(comm_dir / "comm.yaml", set(plc.cpu.tags.data_blocks))
    servers = _doors(plc, config, comm_dir / "lab_state", s7=("127.0.0.1", 0), opcua=("127.0.0.1", 0), lab=True)
    yield servers
    servers.stop()


@pytest.fixture(scope="session")
def read_only_doors(plc, comm_dir):
    """S7 in read-only mode (`s7: {put_get: true, read_only: true}`)."""
    config = CommConfig.model_validate({"s7": {"put_get": True, "read_only": True}})
    servers = _doors(plc, config, comm_dir / "read_only_state", s7=("127.0.0.1", 0))
    yield servers
    servers.stop()


@pytest.fixture(scope="session")
def closed_doors(plc, comm_dir):
    """The defaults: PUT/GET not permitted."""
    servers = _doors(plc, CommConfig(), comm_dir / "closed_state", s7=("127.0.0.1", 0))
    yield servers
    servers.stop()


@pytest.fixture
def own_plc(tmp_path):
    """A PLC of its own, which the test may stop, with an S7 door on the defaults (PUT/GET off)."""
    live = _live_plc()
    live.start()
    servers = _doors(live, CommConfig(), tmp_path, s7=("127.0.0.1", 0))
    yield live, servers
    servers.stop()
    live.stop()


# -- Node.js peers --------------------------------------------------------------------

def node_missing(package: str) -> str | None:
    """Why a Node peer cannot run here (None if it can)."""
    if shutil.which("node") is None:
        return "Node.js is not installed (.ci/run installs it)"
    if not (NODE_DIR / "node_modules" / package).is_dir():
        return f"npm package {package} missing: run `npm ci` in {NODE_DIR} (.ci/run does)"
    return None


def run_node(script: str, *args: str, timeout_s: float = 45.0) -> list[dict]:
    """Run a Node script of tests/comm/node and return its JSON lines."""
    done = subprocess.run(["node", script, *args], cwd=NODE_DIR, capture_output=True, text=True, timeout=timeout_s)
    lines = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert lines, f"{script} printed nothing (exit {done.returncode}): {done.stderr[-2000:]}"
    return lines


@pytest.fixture(scope="session")
def node_red_dir() -> Path:
    """tests/comm/node, where Node-RED and its S7 and OPC UA nodes are installed."""
    for package in ("node-red", "node-red-contrib-s7", "node-red-contrib-opcua"):
        why = node_missing(package)
        if why:
            pytest.skip(why)
    return NODE_DIR


@pytest.fixture(scope="session")
def nodes7():
    """`nodes7(servers, steps)`: run tests/comm/node/s7_client.js against `servers`' S7 door."""
    why = node_missing("nodes7")
    if why:
        pytest.skip(why)

    def run(servers: CommServers, steps: list[dict]) -> list[dict]:
        lines = run_node("s7_client.js", str(servers.endpoints["s7"][1]), json.dumps(steps))
        assert "fatal" not in lines[0], lines
        return lines
    return run


@pytest.fixture(scope="session")
def node_opcua(tmp_path_factory):
    """`node_opcua(scenarios)`: run tests/comm/node/opcua_client.js through those scenarios."""
    why = node_missing("node-opcua-client")
    if why:
        pytest.skip(why)
    pki = tmp_path_factory.mktemp("node-opcua-pki")

    def run(scenarios: list[dict]) -> list[list[dict]]:
        """Each scenario's output lines, in order."""
        lines = run_node("opcua_client.js", json.dumps({"pki": str(pki), "scenarios": scenarios}), timeout_s=90)
        assert "fatal" not in lines[-1] or lines[-1]["fatal"] == "connect", lines[-1]
        return [[line for line in lines if line["scenario"] == k] for k in range(len(scenarios))]
    return run


@pytest.fixture(scope="session")
def comm_tags() -> TagTable:
    return TagTable.from_text(TAGS_YAML, "comm-test-tags.yaml")
