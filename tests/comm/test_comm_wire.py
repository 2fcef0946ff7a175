"""The doors' bytes as Wireshark decodes them, and the S7 replies a real S7-1200 gives.

tshark is the oracle: its s7comm and opcua dissectors were written from real CPUs'
and servers' traffic. Every reply the server sends while python-snap7, nodes7 and
asyncua clients go through their requests is captured on the loopback and must decode
with nothing malformed and nothing unknown. The same judge flags python-snap7's own,
unrepaired server, so it is not a judge that passes everything.
"""
from __future__ import annotations

import asyncio
import socket
import struct
import time

import pytest
import snap7
from snap7.error import S7Error
from snap7.type import Area, Block

from plc.comm import s7pdu, wire

CR = bytes.fromhex("0300001611e00000000100c0010ac1020100c2020101")   # COTP connection request, rack 0 slot 1


def _tshark():
    why = wire.unavailable()
    if why:
        pytest.skip(why)


def _iso(sock: socket.socket, pdu: bytes) -> bytes:
    """Send one S7 PDU over ISO-on-TCP and return the S7 PDU of the reply."""
    sock.sendall(struct.pack(">BBH", 3, 0, 7 + len(pdu)) + b"\x02\xf0\x80" + pdu)
    head = sock.recv(4, socket.MSG_WAITALL)
    body = sock.recv(struct.unpack(">H", head[2:])[0] - 4, socket.MSG_WAITALL)
    return body[3:]


def _connect(port: int) -> socket.socket:
    sock = socket.create_connection(("127.0.0.1", port), timeout=5)
    sock.sendall(CR)
    assert sock.recv(64)[5] == 0xD0
    return sock


def _setup(amq_calling: int, amq_called: int, pdu: int) -> bytes:
    return struct.pack(">BBHHHHBBHHH", 0x32, 1, 0, 1, 8, 0, 0xF0, 0, amq_calling, amq_called, pdu)


def _szl(c: snap7.Client, szl_id: int, index: int) -> bytes:
    """The list as python-snap7 reassembles it: LENTHDR, N_DR, records."""
    szl = c.read_szl(szl_id, index)
    return bytes(b & 0xFF for b in szl.Data[:szl.Header.LengthDR])


@pytest.mark.parametrize("asked, granted", [((8, 8, 480), (3, 3, 240)), ((1, 1, 960), (1, 1, 240)),
                                            ((8, 8, 32), (3, 3, 32))])
def test_setup_grants_what_was_asked_within_the_1200s_limits(doors, asked, granted):
    """Max AmQ 3 and PDU 240 (nodeS7's and gos7's logs of real 1200s), never more than asked."""
    with _connect(doors.endpoints["s7"][1]) as sock:
        reply = _iso(sock, _setup(*asked))
    assert reply[1] == s7pdu.ACK_DATA and struct.unpack(">HHH", reply[14:20]) == granted


def test_a_request_over_the_negotiated_pdu_is_refused_not_served(doors):
    items = [(0x02, 1, 0, 0x83, k, 0) for k in range(21)]          # 21 items: a 264-byte request
    job = s7pdu.read_job(2, items)
    assert len(job) > 240
    with _connect(doors.endpoints["s7"][1]) as sock:
        _iso(sock, _setup(1, 1, 240))
        reply = _iso(sock, job)
        assert reply[1] == s7pdu.ACK and reply[10:12] == b"\x85\x00"
        assert _iso(sock, s7pdu.read_job(3, items[:10]))[1] == s7pdu.ACK_DATA    # the connection stays


def test_identity_lists_read_in_full_by_python_snap7(doors):
    c = snap7.Client()
    c.connect("127.0.0.1", 0, 1, doors.endpoints["s7"][1])
    try:
        info, order = c.get_cpu_info(), c.get_order_code()
        assert info.ASName == b"S71200/ET200MP station_1" and info.Copyright == b"Original Siemens Equipment"
        assert info.ModuleTypeName == b"CPU 1214C DC/DC/DC" and info.ModuleName == b"PLC_1"
        assert info.SerialNumber == b"S C-CAMDRUM-SOFT"
        assert order.OrderCode == b"6ES7 214-1AG40-0XB0" and (order.V1, order.V2, order.V3) == (4, 4, 0)
        module = _szl(c, 0x0011, 0)
        assert struct.unpack(">HH", module[:4]) == (28, 3)
        assert [struct.unpack(">H", module[4 + 28 * k:6 + 28 * k])[0] for k in range(3)] == [1, 6, 7]
        cp = _szl(c, 0x0131, 1)                    # the manual's offsets: LENTHDR, N_DR, index, pdu, anz
        assert struct.unpack(">HHHHH", cp[:10]) == (40, 1, 1, 240, 16)
        with pytest.raises(S7Error, match="0xd402"):
            c.get_cp_info()                         # python-snap7 3.3 asks for index 0, which no manual defines
    finally:
        c.disconnect()


def _mode(c: snap7.Client) -> tuple[int, int, bool, bool]:
    """(requested mode, previous mode) of SZL 16#0424, and the RUN and STOP LEDs of 16#0019."""
    status, leds = _szl(c, 0x0424, 0), _szl(c, 0x0019, 0)
    bzu = status[7]
    lit = {struct.unpack(">H", leds[4 + 4 * k:6 + 4 * k])[0]: leds[6 + 4 * k] for k in range(leds[3])}
    return bzu & 0x0F, bzu >> 4, lit[0x0004] == 1, lit[0x0005] == 1


def test_cpu_status_follows_the_plcs_mode(own_plc):
    live, servers = own_plc                  # PUT/GET off: the status lists answer all the same
    c = snap7.Client()
    try:
        c.connect("127.0.0.1", 0, 1, servers.endpoints["s7"][1])
        assert _mode(c) == (0x8, 0x5, True, False)                   # RUN, after startup
        live.stop()
        live.cpu.stop("test")
        deadline = time.monotonic() + 5
        while _mode(c)[0] != 0x4:
            assert time.monotonic() < deadline, "SZL 16#0424 never showed STOP"
            time.sleep(0.05)
        assert _mode(c) == (0x4, 0x8, False, True)                   # STOP, from RUN
    finally:
        c.disconnect()


# -- tshark ------------------------------------------------------------------------------

def _every_python_snap7_request(port: int) -> int:
    """Each request python-snap7 makes of a PLC, answered or refused; returns how many."""
    c = snap7.Client()
    c.connect("127.0.0.1", 0, 1, port)
    c.use_optimizer = False
    calls = [
        lambda: c.read_area(Area.MK, 0, 30, 2), lambda: c.db_read(2, 0, 8), lambda: c.read_area(Area.PE, 0, 0, 1),
        lambda: c.read_multi_vars([{"area": Area.MK, "start": 30, "size": 2},
                                   {"area": Area.DB, "db_number": 2, "start": 8, "size": 2}]),
        lambda: c.write_area(Area.MK, 0, 20, bytearray(struct.pack(">i", 77))),
        lambda: c.write_area(Area.MK, 0, 80, bytearray([0]), snap7.type.WordLen.Bit),
        lambda: c.write_area(Area.MK, 0, 30, bytearray(2)),               # refused item: 16#03
        lambda: c.db_read(9, 0, 2),                                        # refused item: 16#0A
        lambda: c.read_area(Area.MK, 0, 8190, 4),                          # refused item: 16#05
        c.get_cpu_info, c.get_order_code, c.get_cp_info, c.get_protection, c.read_szl_list,
        *(lambda i=i, x=x: c.read_szl(i, x) for i, x in ((0x0011, 0), (0x0111, 7), (0x001C, 0), (0x011C, 5),
                                                         (0x0131, 1), (0x0232, 4), (0x0424, 0), (0x0019, 0),
                                                         (0x0F11, 0), (0x00A0, 0))),
        c.get_plc_datetime, lambda: c.get_block_info(Block.DB, 2), c.list_blocks,
        c.plc_stop, c.plc_hot_start,
    ]
    for call in calls:
        try:
            call()
        except (S7Error, RuntimeError):
            pass                                   # a refusal is a reply too: it must decode as well
    c.disconnect()
    return len(calls)


def test_every_s7_reply_decodes_cleanly_under_wireshark(doors, nodes7):
    _tshark()
    port = doors.endpoints["s7"][1]
    with wire.capture([port]) as pcap:
        asked = _every_python_snap7_request(port)
        nodes7(doors, [{"read": ["I0.0", "Q0.1", "MW30", "DB2,INT8", "DB2,REAL4", "M10.0"]},
                       {"write": "MD20", "value": 2500}, {"write": "MW30", "value": 1}])
        with _connect(port) as sock:                # the PDU size asked for small, and a request over it
            _iso(sock, _setup(8, 8, 32))
            _iso(sock, s7pdu.read_job(5, [(0x02, 1, 0, 0x83, k, 0) for k in range(3)]))
    frames = wire.judge(pcap, s7=[port])
    assert len(frames) >= asked + 5, f"only {len(frames)} S7 replies captured"
    assert [f for f in frames if f.problem] == []
    info = " ".join(f.info for f in frames)
    assert "ID=0x0424" in info and "ID=0x001c" in info and "Errorcode:[0xd402]" in info


def test_the_judge_flags_the_unrepaired_library_server():
    """python-snap7's own server: its 26-byte 16#0011 record is what Wireshark calls malformed."""
    _tshark()
    from snap7.server import Server

    server = Server(log=False)
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    server.start_to("127.0.0.1", port)
    try:
        with wire.capture([port]) as pcap:
            c = snap7.Client()
            c.connect("127.0.0.1", 0, 1, port)
            c.get_order_code()
            c.disconnect()
    finally:
        server.stop()
    assert any(f.problem for f in wire.judge(pcap, s7=[port]))


def test_every_opcua_reply_decodes_cleanly_under_wireshark(doors):
    _tshark()
    from asyncua import Client, ua

    url = doors.endpoints["opcua"]
    port = int(url.rsplit(":", 1)[1].strip("/"))

    async def session() -> None:
        async with Client(url) as client:
            node = client.get_node('ns=3;s="Steps"."Setpoint_kmh"')
            await node.read_value()
            await node.read_attribute(ua.AttributeIds.UserAccessLevel)
            await client.get_node('ns=3;s="Steps"').get_children()
            try:
                await node.write_value(ua.DataValue(ua.Variant(3.0, ua.VariantType.Float)))
            except ua.UaStatusCodeError:
                pass                                # anonymous: BadUserAccessDenied, a reply all the same
            sub = await client.create_subscription(100, None)
            await sub.subscribe_data_change(client.get_node('ns=3;s="Counter"'))
            await asyncio.sleep(0.5)
            await sub.delete()

    with wire.capture([port]) as pcap:
        asyncio.run(session())
    frames = wire.judge(pcap, opcua=[port])
    assert len(frames) >= 8 and [f for f in frames if f.problem] == []
