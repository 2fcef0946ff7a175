"""The project's own Modbus PDU codec against an independent peer: modbus-tk, through its public API.

Master side: modbus-tk's `RtuMaster.execute` builds each request on a stand-in serial
port; our request frame must be byte for byte the same, and the reply our codec
encodes must read back in modbus-tk as the values it carries. Slave side:
modbus-tk's `Slave.handle_request` answers our request PDUs; our decoder must read
its replies, and our encoder must build the very same bytes.
"""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from plc import modbus_pdu as pdu
from plc.modbus_link import Request, decode_reply, encode_request
from plc.rtu_line import with_crc

tk = pytest.importorskip("modbus_tk.defines", reason="modbus-tk not installed (pip install '.[test]')")
ModbusError = pytest.importorskip("modbus_tk.exceptions").ModbusError
Slave = pytest.importorskip("modbus_tk.modbus").Slave
RtuMaster = pytest.importorskip("modbus_tk.modbus_rtu").RtuMaster


class StandInSerial:
    """What modbus-tk's RtuMaster needs of a pyserial port: it records the request and hands back `reply`."""

    name, is_open, baudrate, timeout, inter_byte_timeout = "stand-in", True, 9600, 1.0, None

    def __init__(self) -> None:
        self.sent, self.reply = b"", b""

    def write(self, data: bytes) -> int:
        self.sent += data
        return len(data)

    def read(self, n: int) -> bytes:
        out, self.reply = self.reply[:n], self.reply[n:]
        return out

    def open(self) -> None: ...

    def close(self) -> None: ...

    def flush(self) -> None: ...

    def reset_input_buffer(self) -> None: ...

    def reset_output_buffer(self) -> None: ...


def tk_master(reply: bytes) -> tuple[RtuMaster, StandInSerial]:
    port = StandInSerial()
    port.reply = reply
    return RtuMaster(port), port


addresses = st.integers(0, 0xFFFF)
registers = st.integers(0, 0xFFFF)
slaves = st.integers(1, 247)


@st.composite
def requests(draw):
    """(function, address, count, values) for every function code the codec knows, within the standard's limits."""
    fc = draw(st.sampled_from(pdu.FUNCTIONS))
    if fc in pdu.BIT_READS:
        count = draw(st.integers(1, 2000))
        return fc, draw(st.integers(0, 0x10000 - count)), count, tuple(draw(st.lists(st.integers(0, 1), min_size=count,
                                                                                     max_size=count)))
    if fc in pdu.REGISTER_READS:
        count = draw(st.integers(1, 125))
        return fc, draw(st.integers(0, 0x10000 - count)), count, tuple(draw(st.lists(registers, min_size=count,
                                                                                     max_size=count)))
    if fc == 5:
        return fc, draw(addresses), 1, (draw(st.integers(0, 1)),)
    if fc == 6:
        return fc, draw(addresses), 1, (draw(registers),)
    values = draw(st.lists(st.integers(0, 1), min_size=1, max_size=1968) if fc == 15
                  else st.lists(registers, min_size=1, max_size=123))
    return fc, draw(st.integers(0, 0x10000 - len(values))), len(values), tuple(values)


def _reply_pdu(fc: int, address: int, count: int, values: tuple) -> bytes:
    """The normal reply our codec builds for a request."""
    if fc in pdu.BIT_READS + pdu.REGISTER_READS:
        return pdu.encode_response(fc, values)
    if fc == 5:
        return pdu.encode_response(5, (pdu.COIL_ON if values[0] else pdu.COIL_OFF,), address=address)
    if fc == 6:
        return pdu.encode_response(6, values, address=address)
    return pdu.encode_response(fc, address=address, count=count)


@settings(max_examples=300, deadline=None)
@given(slaves, requests())
def test_requests_and_replies_agree_with_modbus_tk_as_master(slave, request):
    fc, address, count, values = request
    master, port = tk_master(with_crc(bytes([slave]) + _reply_pdu(fc, address, count, values)))
    if fc in pdu.BIT_READS + pdu.REGISTER_READS:
        got = master.execute(slave, fc, address, quantity_of_x=count)
        assert got == values                                           # our reply, read by modbus-tk
    elif fc in (5, 6):
        got = master.execute(slave, fc, address, output_value=values[0])
        assert got == (address, (pdu.COIL_ON if values[0] else pdu.COIL_OFF) if fc == 5 else values[0])
    else:
        got = master.execute(slave, fc, address, output_value=list(values))
        assert got == (address, count)
    # our request frame is modbus-tk's, byte for byte (through plc.modbus_link as Modbus_Master sends it)
    req = Request(slave, fc, address, count, values if fc in (5, 6, 15, 16) else ())
    assert encode_request(req) == port.sent
    # and the link reads our reply as what was asked for
    outcome = decode_reply(req, with_crc(bytes([slave]) + _reply_pdu(fc, address, count, values)))
    assert outcome == {"status": 0, "values": list(values) if fc in pdu.BIT_READS + pdu.REGISTER_READS else []}


@settings(max_examples=100, deadline=None)
@given(slaves, st.sampled_from(pdu.FUNCTIONS), st.integers(1, 0xFF))
def test_exception_replies_agree_with_modbus_tk(slave, fc, code):
    master, _ = tk_master(with_crc(bytes([slave]) + pdu.encode_exception(fc, code)))
    with pytest.raises(ModbusError) as err:
        if fc in (15, 16):
            master.execute(slave, fc, 0, output_value=[1])
        else:
            master.execute(slave, fc, 0, quantity_of_x=1, output_value=1)
    assert err.value.get_exception_code() == code
    assert pdu.decode_response(pdu.encode_exception(fc, code)) == pdu.Pdu(fc, exception=code)


BLOCKS = {1: tk.COILS, 2: tk.DISCRETE_INPUTS, 3: tk.HOLDING_REGISTERS, 4: tk.ANALOG_INPUTS}


def tk_slave() -> Slave:
    slave = Slave(1)
    for name, kind in BLOCKS.items():
        slave.add_block(str(name), kind, 0, 0x10000)
    return slave


@settings(max_examples=200, deadline=None)
@given(requests())
def test_requests_and_replies_agree_with_modbus_tk_as_slave(request):
    fc, address, count, values = request
    slave = tk_slave()
    request_pdu = pdu.encode_request(fc, address, count, values)
    decoded = pdu.decode_request(request_pdu)
    assert (decoded.function, decoded.address, decoded.count) == (fc, address, count)
    if fc in pdu.BIT_READS + pdu.REGISTER_READS:
        slave.set_values(str(fc), address, list(values))
        answer = slave.handle_request(request_pdu)
        assert answer == pdu.encode_response(fc, values)              # the same bytes as modbus-tk's
        reply = pdu.decode_response(answer)
        assert reply.values[:count] == values and len(reply.values) == (count if fc in (3, 4) else 8 * len(answer[2:]))
        return
    assert decoded.values == ((pdu.COIL_ON if values[0] else pdu.COIL_OFF,) if fc == 5 else values)
    answer = slave.handle_request(request_pdu)
    assert answer == _reply_pdu(fc, address, count, values)          # modbus-tk echoes what our codec encodes
    written = slave.get_values("1" if fc in (5, 15) else "3", address, count)
    assert tuple(int(bool(v)) if fc in (5, 15) else v for v in written) == values
    reply = pdu.decode_response(answer)
    assert reply.address == address and (reply.count == count if fc in (15, 16) else reply.values == decoded.values)


@given(st.binary(min_size=1, max_size=260))
def test_decoders_never_raise_anything_but_pdu_error(data):
    for decode in (pdu.decode_request, pdu.decode_response):
        try:
            decode(data)
        except pdu.PduError:
            pass


def test_known_pdus():
    # MODBUS Application Protocol V1.1b3 §6: the standard's own examples
    assert pdu.encode_request(3, 0x006B, 3) == bytes.fromhex("03006B0003")
    assert pdu.encode_response(3, (0x022B, 0x0000, 0x0064)) == bytes.fromhex("0306022B00000064")
    assert pdu.encode_request(1, 0x0013, 0x13) == bytes.fromhex("0100130013")
    assert pdu.encode_response(1, [1, 0, 1, 1, 0, 0, 1, 1, 1, 1, 0, 1, 0, 1, 1, 0, 1, 0, 1]) == bytes.fromhex("0103CD6B05")
    assert pdu.encode_request(5, 0x00AC, values=(1,)) == bytes.fromhex("0500ACFF00")
    assert pdu.encode_request(6, 0x0001, values=(0x0003,)) == bytes.fromhex("0600010003")
    assert pdu.encode_request(15, 0x0013, values=[1, 0, 1, 1, 0, 0, 1, 1, 1, 0]) == bytes.fromhex("0F0013000A02CD01")
    assert pdu.encode_request(16, 0x0001, values=(0x000A, 0x0102)) == bytes.fromhex("100001000204000A0102")
    assert pdu.encode_response(16, address=0x0001, count=2) == bytes.fromhex("1000010002")
    assert pdu.encode_exception(1, 2) == bytes.fromhex("8102")


@pytest.mark.parametrize("bad", [
    "03006B00",          # FC3 request one byte short
    "03006B000300",      # and one byte long
    "10000100020400",    # FC16 byte count 4, one data byte
    "2B0E0100",          # not a function code the codec knows
    "",
])
def test_malformed_requests(bad):
    with pytest.raises(pdu.PduError):
        pdu.decode_request(bytes.fromhex(bad))


@pytest.mark.parametrize("bad", [
    "0304022B",          # byte count 4, two data bytes
    "0303022B00",        # odd byte count for registers
    "060001",            # echo short
    "8102FF",            # exception with a trailing byte
])
def test_malformed_replies(bad):
    with pytest.raises(pdu.PduError):
        pdu.decode_response(bytes.fromhex(bad))


def test_request_quantities_are_the_slaves_business():
    # a count of 0 or a byte count that does not match the count is well-formed: the slave answers exception 03
    assert pdu.decode_request(bytes.fromhex("0300000000")).count == 0
    odd = pdu.decode_request(bytes.fromhex("1000010002030001FF"))
    assert (odd.count, odd.byte_count, odd.values) == (2, 3, (1,))
