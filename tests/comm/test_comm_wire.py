"""The doors' bytes as Wireshark decodes them, and the S7 replies a real S7-1200 gives.

tshark is the oracle: its s7comm and opcua dissectors were written from real CPUs'
and servers' traffic. Every reply the server sends while python-snap7, nodes7 and
asyncua clients go through their requests is captured on the loopback and must decode
with nothing malformed and nothing unknown. The same judge flags python-snap7's own,
unrepaired server, so it is not a judge that passes everything.
"""
from __future__ import annotations

import socket
import struct
import time

import pytest
import snap7
from snap7.error import S7Error

from plc.comm import s7pdu, wire

_iso, _connect, _setup = wire.iso_exchange, wire.iso_connect, wire.setup_job


def _tshark():
    why = wire.unavailable()
    if why:
        pytest.skip(why)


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

def test_every_s7_reply_decodes_cleanly_under_wireshark(doors, request):
    _tshark()
    try:
        nodes7 = request.getfixturevalue("nodes7")
    except pytest.skip.Exception:
        nodes7 = None                              # without Node.js, python-snap7's requests alone
    port = doors.endpoints["s7"][1]
    with wire.capture([port]) as pcap:
        asked = wire.exercise_s7(port)
        if nodes7 is not None:
            nodes7(doors, [{"read": ["I0.0", "Q0.1", "MW30", "DB2,INT8", "DB2,REAL4", "M10.0"]},
                           {"write": "MD20", "value": 2500}, {"write": "MW30", "value": 1}])
            asked += 3
    frames = wire.judge(pcap, s7=[port])
    assert len(frames) >= asked, f"only {len(frames)} S7 replies captured"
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
    url = doors.endpoints["opcua"]
    port = int(url.rsplit(":", 1)[1].strip("/"))
    with wire.capture([port]) as pcap:
        asked = wire.exercise_opcua(url, 'ns=3;s="Counter"', 'ns=3;s="Steps"."Setpoint_kmh"')
    frames = wire.judge(pcap, opcua=[port])
    assert len(frames) >= asked and [f for f in frames if f.problem] == []
