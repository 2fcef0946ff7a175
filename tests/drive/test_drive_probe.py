"""`camdrum probe` against the emulated drive (`camdrum drive --pty`, 8N1) with deliberately wrong
profiles, and against modbus-tk's RTU slave holding a map filled by hand (a peer that is not ours)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.pty_cable import Cable
from job.probe import main as probe
from rig.profile import PROFILES_DIR, load_profile

pytestmark = [pytest.mark.serial, pytest.mark.subprocess]
REPO = Path(__file__).resolve().parents[2]
NFO = load_profile("nfo-sinus")
NFO_TEXT = (PROFILES_DIR / "nfo-sinus.yaml").read_text()


@pytest.fixture
def drive(drive_process):
    """`drive(*args)`: `camdrum drive --pty --initial-mode bus ARGS`; its master's path."""
    def start(*args: str) -> str:
        _, path = drive_process("--pty", "--initial-mode", "bus", "--watchdog-ms", "0", *args)
        assert path.startswith("/dev/"), path
        return path
    return start


def run(capsys, tmp_path, *argv: str) -> tuple[int, str, dict]:
    out = tmp_path / "probe.json"
    code = probe([*argv, "--timeout", "0.5", "--json", str(out)])
    return code, capsys.readouterr().out, json.loads(out.read_text()) if out.exists() else {}


def by_name(report: dict) -> dict:
    return {f["name"]: f for f in report["fields"]}


def test_the_drives_own_profile_answers_plausibly_and_exits_0(drive, capsys, tmp_path):
    code, out, report = run(capsys, tmp_path, "--port", drive(), "--profile", "nfo-sinus")
    assert code == 0, out
    assert len(report["fields"]) == len(NFO.fields) and not report["contradictions"]
    fields = by_name(report)
    assert fields["MODE"]["raw"] == [3] and fields["MODE"]["where"] == "ADI 34 = 660 (40661)"
    assert fields["PRESET_1"]["raw"] == [1610] and fields["PRESET_1"]["value"] == 16.1
    assert fields["PRESET_1"]["emulator_only"] and fields["OP_TIME"]["raw"] == [0, 0]   # one read, both words
    assert "25 of 25 fields answered, 25 plausibly and uncontradicted" in out


def test_presets_in_hz_x100_against_a_drive_holding_hz_x10_contradict(drive, capsys, tmp_path):
    code, out, report = run(capsys, tmp_path, "--port", drive("--profile", "nfo-sinus-hz10"), "--profile", "nfo-sinus")
    assert code == 1
    fields = by_name(report)
    assert fields["PRESET_1"]["raw"] == [161] and fields["PRESET_1"]["value"] == 1.61
    assert fields["PRESET_1"]["contradicts"] == [
        "preset 16.1 Hz reads 161: the drive holds it at Hz x10, not the profile's scale 100"]
    assert [c.split(":")[0] for c in report["contradictions"]] == [f"PRESET_{k}" for k in range(1, 8)]
    assert "CONTRADICTS" in out and "contradicts the profile: PRESET_7" in out


def test_a_field_at_an_adi_the_drive_does_not_have_is_exception_02(drive, capsys, tmp_path):
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(NFO_TEXT.replace("adi: 147,", "adi: 160,"))
    code, out, report = run(capsys, tmp_path, "--port", drive(), "--profile", str(wrong))
    assert code == 1
    sel = by_name(report)["PRESET_SEL"]
    assert sel["reply"] == "exception 02 (illegal data address)" and sel["exception"] == 2 and sel["raw"] == []
    assert report["contradictions"] == ["PRESET_SEL: exception 02: the drive has no register here"]
    assert "24 of 25 fields answered" in out


def test_the_write_test_writes_reads_back_and_restores(drive, capsys, tmp_path):
    path = drive()
    code, out, report = run(capsys, tmp_path, "--port", path, "--write-test")
    assert code == 0, out
    assert report["write_test"] == {"field": "PRESET_1", "ok": True, "original": [1610], "written": [1611]}
    code, _, again = run(capsys, tmp_path, "--port", path)
    assert code == 0 and by_name(again)["PRESET_1"]["raw"] == [1610]


def test_a_refused_write_test_fails_and_leaves_the_field_as_it_was(drive, capsys, tmp_path):
    path = drive("--initial-mode", "local")          # the emulated NFO refuses writes outside bus mode
    code, out, report = run(capsys, tmp_path, "--port", path, "--write-test", "PRESET_2")
    assert code == 1 and report["write_test"]["failed"] == "write: exception 01 (illegal function)"
    assert "write test of PRESET_2: write: exception 01" in out
    assert by_name(report)["MODE"]["raw"] == [1]


def test_the_write_test_refuses_a_read_only_field_before_any_request(capsys):
    assert probe(["--port", "/dev/ttyNOPE9", "--write-test", "FREQ_OUT"]) == 2
    err = capsys.readouterr().err
    assert err == ("camdrum probe: --write-test FREQ_OUT: the profile has it as read; "
                   "only read-write fields are written\n")


def test_no_reply_to_the_first_read_is_a_connection_error(drive, capsys):
    assert probe(["--port", drive(), "--id", "7", "--timeout", "0.3"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("camdrum probe: no reply from id 7 on /dev/") and "(SPEED_SET)" in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("port, says", [
    ("/dev/ttyNOPE9", "camdrum probe: cannot open /dev/ttyNOPE9 at 9600 Bd"),
    ("/dev/ttyUSB0@fast", "camdrum probe: --port '/dev/ttyUSB0@fast': expected DEVICE@BAUD"),
    ("tcp://gateway", "camdrum probe: --port 'tcp://gateway': expected tcp://host:port"),
])
def test_usage_and_connection_errors_are_one_line_and_exit_2(port, says):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    done = subprocess.run([sys.executable, "-m", "camdrum.cli", "probe", "--port", port], cwd=REPO, env=env, check=False,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith(says) and done.stderr.count("\n") == 1, done.stderr




@pytest.fixture
def tk_drive():
    """modbus-tk's RTU slave 1 with the nfo-sinus map by hand: 32-bit values low word first, no ADI 151."""
    pytest.importorskip("modbus_tk", reason="modbus-tk not installed (pip install '.[test]')")
    import serial
    from modbus_tk import defines as cst
    from modbus_tk.modbus_rtu import RtuServer

    cable = Cable()
    server = RtuServer(serial.Serial(cable.a.path, baudrate=9600, bytesize=8, parity="N", stopbits=1),
                       error_on_missing_slave=False)
    server.start()
    slave = server.add_slave(1)
    values = {"MODE": [3], "SMODE": [0], "FREQ_OUT": [161], "FREQ_SET": [161], "CTRL_FREQ": [161],
              "OP_TIME": [0xD687, 0x0012],      # 12345.67 h, low word first
              "RUN_TIME": [0x3039, 0x0000],     # 123.45 h, low word first
              "I_RMS": [8113, 0],               # 8.113 A, low word first
              **{f"PRESET_{k}": [round(hz * 100)] for k, hz in enumerate(NFO.limits.presets_hz, start=1)}}
    for f in NFO.fields:
        if f.name != "FAULT_RST":
            slave.add_block(f.name, cst.HOLDING_REGISTERS, NFO.base_address(f), f.words)
            slave.set_values(f.name, NFO.base_address(f), values.get(f.name, [0] * f.words))
    yield cable.b.path, slave
    server.stop()
    cable.close()


@pytest.mark.filterwarnings("ignore:isSet:DeprecationWarning")   # modbus-tk 1.1.5
def test_against_modbus_tk_a_low_word_first_drive_and_a_missing_adi(tk_drive, capsys, tmp_path):
    path, slave = tk_drive
    code, _, report = run(capsys, tmp_path, "--port", path, "--write-test", "PRESET_3")
    assert code == 1
    fields = by_name(report)
    assert fields["OP_TIME"]["raw"] == [0xD687, 0x0012] and fields["OP_TIME"]["plausible"] is False
    assert fields["OP_TIME"]["contradicts"][0].startswith("word order: low word first gives 12345.7 h, plausible")
    assert fields["I_RMS"]["contradicts"][0].startswith("word order: low word first gives 8.113 A")
    # 123.45 h reads 8.09 million h high word first: implausible, and sane the other way
    assert fields["RUN_TIME"]["contradicts"][0].startswith("word order: low word first gives 123.45 h")
    assert fields["FAULT_RST"]["exception"] == 2
    assert fields["FREQ_OUT"]["value"] == 16.1 and not fields["PRESET_3"]["contradicts"]
    assert {c.split(":")[0] for c in report["contradictions"]} == {"OP_TIME", "RUN_TIME", "I_RMS", "FAULT_RST"}
    assert report["write_test"]["ok"] and report["write_test"]["written"] == [2684]
    preset_3 = next(f for f in NFO.fields if f.name == "PRESET_3")
    assert list(slave.get_values("PRESET_3", NFO.base_address(preset_3), 1)) == [2683]   # restored


def test_port_forms_and_a_32_bit_value_plausible_both_ways():
    from job.probe import FieldResult, check, parse_port

    assert (parse_port("/dev/ttyUSB0@19200").device, parse_port("/dev/ttyUSB0@19200").baud) == ("/dev/ttyUSB0", 19200)
    assert str(parse_port("tcp://10.0.0.5:502")) == "tcp://10.0.0.5:502"
    op = next(f for f in NFO.fields if f.name == "OP_TIME")
    r = FieldResult(op.name, op.role.value, "", 0, 3, op.status, False, reply="ok", raw=[0, 5])
    check(NFO, op, r)
    assert r.good and r.value == 0.05
    assert r.notes == ["low word first would read 3276.8 h: compare with the drive's panel"]


@pytest.mark.filterwarnings("ignore:isSet:DeprecationWarning")   # modbus-tk 1.1.5
def test_with_word_order_little_the_low_word_first_drive_reads_right(tk_drive, capsys, tmp_path):
    path, _ = tk_drive
    little = tmp_path / "little.yaml"
    little.write_text(NFO_TEXT.replace("word_order: big ", "word_order: little"))
    code, _, report = run(capsys, tmp_path, "--port", path, "--profile", str(little))
    assert code == 1 and report["contradictions"] == ["FAULT_RST: exception 02: the drive has no register here"]
    fields = by_name(report)
    assert (fields["OP_TIME"]["value"], fields["RUN_TIME"]["value"], fields["I_RMS"]["value"]) == (12345.67, 123.45, 8.113)
