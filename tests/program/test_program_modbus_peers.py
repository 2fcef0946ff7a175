"""The project's Modbus master against an independent slave: modbus-tk's RTU server on a pty.

modbus-tk holds the nfo-sinus register map (one block per ADI, so an access off an
ADI's base register is refused with exception 02, as the profile says). The master is
the project's own: `Modbus_Master` from `plc.modbus` over `SerialLink`, and then the
whole program through `build_session(wiring=Wiring.PORT, ...)`, as `camdrum run --port` uses it.
STATUS words are the manual's literal values.
"""
from __future__ import annotations

import time

import pytest

from rig.profile import Role, load_profile
from tests.pty_cable import Cable
from plc.modbus import Modbus_Comm_Load, Modbus_Master, Port
from plc.modbus_link import SerialLink

modbus_tk = pytest.importorskip("modbus_tk", reason="modbus-tk not installed (pip install '.[test]')")
from modbus_tk import defines as cst  # noqa: E402
from modbus_tk.modbus_rtu import RtuServer  # noqa: E402

pytestmark = [pytest.mark.serial, pytest.mark.filterwarnings("ignore:isSet:DeprecationWarning")]  # modbus-tk 1.1.5
NFO = load_profile("nfo-sinus")


def reg(role: str) -> int:
    return NFO.base_address(NFO.field(Role(role)))




@pytest.fixture
def tk_slave():
    """modbus-tk's RTU server as slave 1, holding the nfo-sinus map; yields (master's path, its slave)."""
    import serial

    cable = Cable()
    server = RtuServer(serial.Serial(cable.a.path, baudrate=9600, bytesize=8, parity="N", stopbits=1),
                       error_on_missing_slave=False)
    server.start()
    slave = server.add_slave(1)
    for f in NFO.fields:
        slave.add_block(f.name, cst.HOLDING_REGISTERS, NFO.base_address(f), f.words)
    slave.set_values("FREQ_OUT", reg("output_hz"), [161])
    slave.set_values("I_RMS", reg("current_a"), [0, 8113])
    yield cable.b.path, slave
    server.stop()
    cable.close()


def transact(m: Modbus_Master, scan, timeout_s: float = 5.0, **pins) -> Modbus_Master:
    """A REQ edge, then calls every 2 ms until DONE or ERROR (real time)."""
    m(scan, REQ=True, **pins)
    end = time.monotonic() + timeout_s
    while not (m.DONE or m.ERROR):
        assert time.monotonic() < end, "Modbus_Master never finished"
        time.sleep(0.002)
        m(scan, REQ=False, **pins)
    return m


def test_our_master_against_modbus_tk_holding_the_nfo_map(tk_slave, scan):
    path, slave = tk_slave
    link = SerialLink(path)
    port = Port(link)
    load = Modbus_Comm_Load(port)
    load.RETRIES, load.RESP_TO = 1, 300
    load(scan, REQ=True, PORT=1, BAUD=9600, PARITY=0)
    assert load.DONE
    m = Modbus_Master(port)
    try:
        def do(mb=1, mode=0, addr=0, n=1, ptr="%MW100"):
            return transact(m, scan, MB_ADDR=mb, MODE=mode, DATA_ADDR=40001 + addr, DATA_LEN=n, DATA_PTR=ptr)

        assert do(addr=reg("output_hz")).DONE and scan.mem["%MW100"] == 161
        assert do(addr=reg("current_a"), n=2).DONE and (scan.mem["%MW100"], scan.mem["%MW102"]) == (0, 8113)
        scan.mem["%MW200"] = 222
        assert do(mode=1, addr=reg("setpoint_hz"), ptr="%MW200").DONE                      # FC6
        assert slave.get_values("FREQ_SET", reg("setpoint_hz"), 1) == (222,)
        scan.mem["%MW200"], scan.mem["%MW202"] = 1, 2
        assert do(mode=2, addr=reg("current_a"), n=2, ptr="%MW200").DONE                   # FC16
        assert slave.get_values("I_RMS", reg("current_a"), 2) == (1, 2)
        r = do(addr=reg("output_hz") + 1)                     # off the ADI's base: exception 02
        assert r.ERROR and r.STATUS == 0x8383
        t0 = time.monotonic()
        r = do(mb=2, addr=reg("output_hz"))                   # nobody is slave 2: RESP_TO, a retry, RESP_TO
        assert r.ERROR and r.STATUS == 0x80C8 and time.monotonic() - t0 >= 0.6
        scan.mem["%MW200"] = 3
        assert do(mb=0, mode=1, addr=reg("mode"), ptr="%MW200").DONE                       # broadcast
        deadline = time.monotonic() + 2  # modbus-tk applies it after its own t3.5, in its own thread
        while slave.get_values("MODE", reg("mode"), 1) != (3,):
            assert time.monotonic() < deadline, "modbus-tk never applied the broadcast"
            time.sleep(0.01)
    finally:
        link.close()
    assert link.stats.by_status == {0: 5, 0x8383: 1, 0x80C8: 1}
    assert link.stats.attempts == 8 and link.stats.broadcasts == 1


def test_the_program_runs_its_read_cycle_against_modbus_tk(tk_slave, tags):
    """The whole program over `--port`'s path: initialise, then the nine-parameter read cycle."""
    from job.session import DriveOptions, Wiring, build_session

    path, slave = tk_slave
    session = build_session("demo", wiring=Wiring.PORT, drive=DriveOptions(device=path, emulated=True), actions=[], tags=tags)
    try:
        session.start()
        session.cpu.queue_write("Init_Button", True)
        session.run_for(0.1)
        session.cpu.queue_write("Init_Button", False)
        session.run_for(1.5)
    finally:
        session.close()
    assert slave.get_values("MODE", reg("mode"), 1) == (NFO.modes.bus,)
    assert session.cpu.read("Drive_Bus_Standby") and not session.cpu.read("Comm_Fault")
    assert session.cpu.read("Drive_Output_Hz") == pytest.approx(16.1)
    stats = session.port.link.stats
    assert set(stats.by_status) == {0} and stats.transactions >= 20
