"""S7 communication (PUT/GET) on ISO-on-TCP, as an S7-1200 answers it.

python-snap7's pure-Python server does the TCP, TPKT and COTP work, the
communication setup's framing and the SZL and clock requests. Its own handling of
"read var" and "write var" is replaced, through its one dispatch method
`_process_request`, by ours: its reads and writes go straight to registered
buffers (no veto, no per-item return codes, bit offsets dropped), and a CPU must
answer from the last cycle's image, refuse by its access rules, and queue writes for
the next cycle. Three more overrides, each small:

- the connection request must call rack 0, slot 1 (or 0), as the S7-1200 takes;
- the communication setup grants at most the S7-1200's 240 bytes and 3 parallel jobs,
  never more than the client asked for; a request longer than that is refused (16#8500);
- start/stop, block upload/download and delete are refused ("function not
  available"), since no S7-1200 lets a PUT/GET partner do them;
- every user-data reply is ours or repaired: the system status lists (`s7szl`) are an
  S7-1200's, in the manual's record layouts, fragmented when longer than a PDU, and the
  library's user-data errors name the request's own function group with a code a CPU uses;
- the listening socket is bound without the library's SO_REUSEPORT, with which a
  second server would bind the same port and the kernel would share the clients out
  between the two PLCs.
"""
from __future__ import annotations

import logging
import socket
import struct
import threading
import time
from typing import Any

from snap7.error import S7ConnectionError
from snap7.server import CPUState, Server, ServerState

from plc.comm import access, s7pdu, s7szl
from plc.comm.access import AccessRules, Refused
from plc.comm.image import ImageReader
from plc.comm.s7szl import CONNECTIONS, PDU_SIZE

SETUP = 0xF0
MAX_AMQ = 3
"""Parallel jobs the S7-1200 grants (nodeS7's logs of real 1200s: "PDU 240 and 3 max parallel")."""
REFUSED_FUNCTIONS = {0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F, 0x28, 0x29}
"""Request download, download block, download ended, start upload, upload, end upload,
PLC control (start, compress, copy RAM to ROM, delete), PLC stop."""
RACK, SLOTS = 0, (0, 1)

ITEM_CODE = {
    access.READ_ONLY: s7pdu.ACCESS_DENIED,
    access.UNTAGGED: s7pdu.ACCESS_DENIED,
    access.LIMITS: s7pdu.ACCESS_DENIED,
    access.TYPE: s7pdu.TYPE_INCONSISTENT,
    access.ADDRESS: s7pdu.ADDRESS_OUT_OF_RANGE,
    access.ABSENT: s7pdu.OBJECT_DOES_NOT_EXIST,
}
"""Refusal kind -> item return code. The CPU has no code for "outside the HMI's
limits"; access denied is the nearest."""

log = logging.getLogger(__name__)


class S7Server(Server):
    """The S7 door: reads from `image`, rules from `rules`, writes through `channel` (None: no write path)."""

    def __init__(self, image: ImageReader, rules: AccessRules, put_get: bool, channel: Any | None,
                 name: str = "PLC_1") -> None:
        super().__init__(log=False, max_clients=CONNECTIONS)
        self.image, self.rules, self.put_get, self.channel, self.name = image, rules, put_get, channel, name
        self._pdu: dict[tuple[str, int], int] = {}
        self._fragments: dict[tuple[str, int], tuple[int, list[bytes]]] = {}
        self._sequence = 0
        mode = image.snapshot().mode
        self._mode = (mode, {"RUN": "STARTUP"}.get(mode, "STOP"), time.time())   # as after power-on

    # -- connection ---------------------------------------------------------------

    def start(self, tcp_port: int = 102) -> int:
        """Listen on `tcp_port`: the library's start, with SO_REUSEADDR (a restart need not wait) but not SO_REUSEPORT."""
        if self.running:
            raise S7ConnectionError("Server is already running")
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((self.host, tcp_port))
            sock.listen(5)
        except OSError as exc:
            sock.close()
            raise S7ConnectionError(f"Failed to start server: {exc}") from None
        self.port, self.server_socket = tcp_port, sock
        self.running, self.state, self.cpu_state = True, ServerState.RUNNING, CPUState.RUN
        self.server_thread = threading.Thread(target=self._server_loop, name="s7-accept", daemon=True)
        self.server_thread.start()
        return 0

    def _handle_client(self, client_socket: socket.socket, address: tuple[str, int]) -> None:
        """Refuse a connection request to another rack or slot before the library accepts it."""
        tsap = _called_tsap(client_socket)
        if tsap is None or len(tsap) != 2 or tsap[1] >> 5 != RACK or tsap[1] & 0x1F not in SLOTS:
            log.info("S7: %s asked for TSAP %s: refused (rack 0, slot 1)", address, tsap and tsap.hex())
            try:
                client_socket.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        try:
            super()._handle_client(client_socket, address)
        finally:
            self._pdu.pop(address, None)
            self._fragments.pop(address, None)

    def _process_request(self, request_data: bytes, client_address: tuple[str, int]) -> bytes | None:
        pdu = request_data
        if len(pdu) < 10 or pdu[0] != 0x32:
            return super()._process_request(request_data, client_address)
        ref = struct.unpack_from(">H", pdu, 4)[0]
        if pdu[1] == s7pdu.JOB and len(pdu) >= 18 and pdu[10] == SETUP:
            return self._setup(pdu, ref, client_address)
        if len(pdu) > self._pdu.get(client_address, PDU_SIZE):
            # what a CPU answers to a request over the negotiated size (node-red-contrib-s7 issue 134)
            return s7pdu.error_reply(ref, s7pdu.DATA_OVER_PDU)
        if pdu[1] == s7szl.USERDATA:
            return self._userdata(pdu, client_address)
        if pdu[1] == s7pdu.JOB and len(pdu) >= 11:
            function = pdu[10]
            if function in (s7pdu.READ, s7pdu.WRITE):
                return self._var_job(pdu, ref, client_address)
            if function in REFUSED_FUNCTIONS:
                return s7pdu.error_reply(ref, s7pdu.FUNCTION_NOT_AVAILABLE)
        return super()._process_request(request_data, client_address)

    def _setup(self, pdu: bytes, ref: int, client: tuple[str, int]) -> bytes:
        """Grant what was asked, capped at the CPU's own limits: never more."""
        calling, called, wanted = struct.unpack_from(">HHH", pdu, 12)
        size = self._pdu[client] = min(wanted, PDU_SIZE)
        params = struct.pack(">BBHHH", SETUP, 0, max(1, min(calling, MAX_AMQ)), max(1, min(called, MAX_AMQ)), size)
        return struct.pack(">BBHHHHBB", 0x32, s7pdu.ACK_DATA, 0, ref, len(params), 0, 0, 0) + params

    # -- user data: system status lists, and the library's other services repaired ------

    def _userdata(self, pdu: bytes, client: tuple[str, int]) -> bytes | None:
        try:
            job = s7szl.parse_userdata(pdu)
        except s7szl.BadUserData as exc:
            log.info("S7: malformed user data from %s: %s", client, exc)
            return s7pdu.error_reply(struct.unpack_from(">H", pdu, 4)[0], s7pdu.INVALID_JOB)
        if job.kind != s7szl.REQUEST:
            return None
        if job.group == s7szl.GROUP_CPU and job.subfunction == s7szl.READ_SZL:
            return self._read_szl(job, client)
        reply = super()._process_request(pdu, client)
        if reply is None or len(reply) < 26 or reply[1] != s7szl.USERDATA:
            return reply
        if reply[10 + struct.unpack_from(">H", reply, 6)[0]] not in (s7szl.OK, s7szl.NO_DATA):
            # the library answers every user-data error as a "Read SZL" with a bare return code
            return s7szl.error_reply(job, s7szl.NOT_IMPLEMENTED)
        return reply

    def _read_szl(self, job: s7szl.UserData, client: tuple[str, int]) -> bytes:
        """The first fragment of a list, or (a follow-up: no data, its sequence) the next one."""
        pending = self._fragments.pop(client, None)
        if job.return_code == s7szl.NO_DATA and not job.data:
            if pending is None or pending[0] != job.sequence:
                return s7szl.error_reply(job, s7szl.SZL_NOT_AVAILABLE)
            sequence, rest = pending
        else:
            if len(job.data) != 4:
                return s7szl.error_reply(job, s7szl.SZL_NOT_AVAILABLE)
            szl_id, index = struct.unpack(">HH", job.data)
            found = s7szl.szl(szl_id, index, self._status(), self.name)
            if isinstance(found, int):
                return s7szl.error_reply(job, found)
            self._sequence = self._sequence % 255 + 1
            sequence, rest = self._sequence, s7szl.fragments(found, self._pdu.get(client, PDU_SIZE))
        if len(rest) > 1:
            self._fragments[client] = (sequence, rest[1:])
            return s7szl.reply(job, rest[0], sequence, more=True)
        return s7szl.reply(job, rest[0], sequence if pending else 0)

    def _status(self) -> s7szl.CPUStatus:
        """The CPU's mode from the image, and when it last changed as this door saw it."""
        mode = self.image.snapshot().mode
        if mode != self._mode[0]:
            self._mode = (mode, self._mode[0], time.time())
        self.cpu_state = CPUState.RUN if mode == "RUN" else CPUState.STOP
        return s7szl.CPUStatus(*self._mode)

    # -- jobs ---------------------------------------------------------------------

    def _var_job(self, pdu: bytes, ref: int, client: tuple[str, int]) -> bytes:
        remote = f"{client[0]}:{client[1]}"
        if not self.put_get:
            if pdu[10] == s7pdu.WRITE and self.channel is not None:
                self.channel.refused("s7", {"remote": remote}, "write", None,
                                     "PUT/GET is not permitted in the configuration")
            return s7pdu.error_reply(ref, s7pdu.FUNCTION_NOT_AVAILABLE)
        try:
            job = s7pdu.parse_job(pdu)
        except s7pdu.BadJob as exc:
            log.info("S7: malformed job from %s: %s", remote, exc)
            return s7pdu.error_reply(ref, s7pdu.INVALID_JOB)
        snapshot = self.image.snapshot()
        self.cpu_state = CPUState.RUN if snapshot.mode == "RUN" else CPUState.STOP
        if job.function == s7pdu.READ:
            reply = s7pdu.read_reply(ref, [self._read(snapshot, item) for item in job.items])
            if len(reply) > self._pdu.get(client, PDU_SIZE):
                return s7pdu.error_reply(ref, s7pdu.DATA_OVER_PDU)
            return reply
        return s7pdu.write_reply(ref, self._write(snapshot, job.items, remote))

    def _read(self, snapshot, item: s7pdu.Item) -> tuple[int, bytes, bool]:
        bit = item.transport == s7pdu.BIT
        if item.area is None:
            return s7pdu.OBJECT_DOES_NOT_EXIST, b"", bit
        if item.transport not in s7pdu.ELEMENT_BYTES or (bit and item.count != 1):
            return s7pdu.TYPE_NOT_SUPPORTED, b"", bit
        try:
            data = self.rules.read(snapshot, item.area, item.db, item.start, item.nbytes)
        except Refused as exc:
            return ITEM_CODE[exc.kind], b"", bit
        if bit:
            data = bytes([data[0] >> item.bit & 1])
        return s7pdu.OK, data, bit

    def _write(self, snapshot, items: tuple[s7pdu.Item, ...], remote: str) -> list[int]:
        who = {"remote": remote}
        codes: list[int] = []
        accepted: list[tuple[int, list[access.Write]]] = []
        for k, item in enumerate(items):
            target = _describe(item)
            try:
                writes = self._item_writes(snapshot, item)
            except Refused as exc:
                codes.append(ITEM_CODE[exc.kind])
                if self.channel is not None:
                    self.channel.refused("s7", who, target, item.data.hex(), exc.reason)
                continue
            except _Mismatch as exc:
                codes.append(exc.code)
                continue
            codes.append(s7pdu.OK)
            accepted.append((k, writes))
        if accepted:
            batch = [w for _, writes in accepted for w in writes]
            failure = self.channel.submit("s7", who, batch) if self.channel is not None else "no write path"
            if failure is not None:
                for k, _ in accepted:
                    codes[k] = s7pdu.ACCESS_DENIED
        return codes

    def _item_writes(self, snapshot, item: s7pdu.Item) -> list[access.Write]:
        if item.area is None:
            raise Refused(access.ABSENT, f"area code 16#{item.area_code:02X} does not exist")
        if item.transport not in s7pdu.ELEMENT_BYTES:
            raise _Mismatch(s7pdu.TYPE_NOT_SUPPORTED)
        if item.transport == s7pdu.BIT:
            if item.count != 1 or len(item.data) != 1:
                raise _Mismatch(s7pdu.TYPE_INCONSISTENT)
            return [self.rules.write_bit(snapshot, item.area, item.db, item.start, item.bit, item.data[0] & 1 == 1)]
        if len(item.data) != item.nbytes:
            raise _Mismatch(s7pdu.TYPE_INCONSISTENT)
        return self.rules.write_bytes(snapshot, item.area, item.db, item.start, item.data)


class _Mismatch(Exception):
    def __init__(self, code: int) -> None:
        self.code = code


def _describe(item: s7pdu.Item) -> str:
    if item.transport == s7pdu.BIT:
        return f"%DB{item.db}.DBX{item.start}.{item.bit}" if item.area == "DB" else f"%{item.area}{item.start}.{item.bit}"
    span = f"{item.start}" + (f"..{item.start + item.nbytes - 1}" if item.nbytes > 1 else "")
    return f"%DB{item.db}.DBB{span}" if item.area == "DB" else f"%{item.area or '?'}B{span}"


def _called_tsap(sock: socket.socket, timeout_s: float = 5.0) -> bytes | None:
    """The called TSAP of the COTP connection request waiting on `sock`, read without consuming it."""
    deadline = time.monotonic() + timeout_s
    data = b""
    try:
        while time.monotonic() < deadline:
            sock.settimeout(max(0.01, deadline - time.monotonic()))
            data = sock.recv(512, socket.MSG_PEEK)
            if not data:
                return None
            if len(data) >= 4 and len(data) >= struct.unpack_from(">H", data, 2)[0]:
                break
            time.sleep(0.001)
    except OSError:
        return None
    # TPKT (4) + COTP CR: length, 0xE0, dst ref (2), src ref (2), class, then parameters
    if len(data) < 11 or data[5] & 0xF0 != 0xE0:
        return None
    at, end = 11, min(len(data), 5 + data[4])
    while at + 2 <= end:
        code, length = data[at], data[at + 1]
        if code == 0xC2:
            return data[at + 2:at + 2 + length]
        at += 2 + length
    return None
