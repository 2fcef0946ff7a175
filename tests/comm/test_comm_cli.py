"""The doors from the command line: options, configuration errors, and a real `camdrum run` served live."""
from __future__ import annotations

import json
import os
import re
import select
import socket
import struct
import subprocess
import sys
import time

import pytest
import snap7
from snap7.type import Area

from job.run_cli import main as run_main
from plc.comm.config import load_comm_config, parse_listen
from plc.errors import ConfigError


@pytest.mark.parametrize("text, want", [("1102", ("127.0.0.1", 1102)), ("0.0.0.0:102", ("0.0.0.0", 102)),
                                        ("[::1]:4840", ("::1", 4840))])
def test_listen_addresses(text, want):
    assert parse_listen(text, "--s7") == want


@pytest.mark.parametrize("text", ["abc", "70000", "host:", ":-1"])
def test_bad_listen_addresses_say_what_is_expected(text):
    with pytest.raises(ConfigError, match=r"expected \[HOST:\]PORT"):
        parse_listen(text, "--s7")
    with pytest.raises(ConfigError, match=r"e\.g\. --opcua 4840 or --opcua 0\.0\.0\.0:4840$"):
        parse_listen(text, "--opcua")


@pytest.mark.parametrize("yaml_text, line, field", [
    ("s7:\n  put_get: true\n  putget: false\n", 3, "s7.putget"),
    ("data_blocks:\n  9: {name: Nine}\n", 2, "data_blocks.9"),
    ("opcua:\n  security: [None, Basic128]\n", 2, "opcua.security.1"),
    ("opcua:\n  certificate: own.der\n", 1, "opcua"),
    ("opcua:\n  users_file: nobody.yaml\n", 2, "opcua.users_file"),
    ("opcua:\n  trusted:\n    - .\n    - no-such-folder\n", 4, "opcua.trusted.1"),
])
def test_configuration_errors_name_file_line_and_field(tmp_path, yaml_text, line, field):
    path = tmp_path / "comm.yaml"
    path.write_text(yaml_text)
    with pytest.raises(ConfigError) as exc:
        load_comm_config(path, {2})
    assert exc.value.file == str(path) and exc.value.line == line and exc.value.field == field, str(exc.value)


def test_defaults_are_the_safe_ones():
    cfg = load_comm_config(None)
    assert cfg.s7.put_get is False and cfg.s7.read_only is False
    assert [p.value for p in cfg.opcua.security] == ["Basic256Sha256_SignAndEncrypt", "Basic256Sha256_Sign"]
    assert cfg.opcua.trusted == []


@pytest.mark.parametrize("argv, message", [
    (["--s7", "nonsense"], "expected [HOST:]PORT"),
    (["--opcua", "1:2:x"], "expected [HOST:]PORT"),
    (["--lab"], "--lab opens no door by itself"),
])
def test_cli_refuses_bad_options_with_exit_2(capsys, argv, message):
    assert run_main(["--plant", "standin", "--no-trace", "-q", *argv]) == 2
    assert message in capsys.readouterr().err


def test_cli_refuses_a_bad_configuration_with_exit_2(capsys, tmp_path):
    bad = tmp_path / "comm.yaml"
    bad.write_text("s7:\n  put_get: maybe\n")
    assert run_main(["--plant", "standin", "--no-trace", "-q", "--s7", "0", "--comm-config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2: field 's7.put_get'" in err and "Traceback" not in err


def test_a_port_taken_is_a_message_and_exit_2(capfd):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert run_main(["--plant", "standin", "--no-trace", "-q", "--opcua", str(port)]) == 2
    err = capfd.readouterr().err                       # the communication process's stderr too
    assert f"OPC UA: cannot listen on 127.0.0.1:{port}" in err and "Traceback" not in err


def test_a_certificate_that_is_none_is_named_with_its_field(capfd, tmp_path):
    (tmp_path / "not.pem").write_text("-----BEGIN CERTIFICATE-----\nbm90IGEgY2VydA==\n-----END CERTIFICATE-----\n")
    (tmp_path / "comm.yaml").write_text("opcua: {certificate: not.pem, private_key: not.pem}\n")
    assert run_main(["--plant", "standin", "--no-trace", "-q", "--opcua", "0",
                     "--comm-config", str(tmp_path / "comm.yaml")]) == 2
    err = capfd.readouterr().err
    assert f"opcua.certificate {tmp_path / 'not.pem'}: expected an X.509 certificate" in err, err


def test_camdrum_run_serves_the_bench_program_live(tmp_path):
    """The bench's own program and tag table, over S7, while `camdrum run` drives the drum."""
    (tmp_path / "comm.yaml").write_text("s7: {put_get: true}\n")
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "run", "--plant", "standin", "--timeout", "8",
                             "--no-trace", "--s7", "0", "--comm-config", "comm.yaml", "--comm-state", "state"],
                            cwd=tmp_path, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    try:
        port, seen, fd = None, b"", proc.stderr.fileno()
        deadline = time.monotonic() + 60
        while port is None and (left := deadline - time.monotonic()) > 0:   # every read bounded
            if not select.select([fd], [], [], left)[0]:
                break
            chunk = os.read(fd, 4096)
            assert chunk, f"camdrum run ended early (exit {proc.poll()}): {seen.decode(errors='replace')}"
            seen += chunk
            m = re.search(rb"S7 communication on 127\.0\.0\.1:(\d+)", seen)
            port = m and int(m.group(1))
        assert port, f"camdrum run did not say where S7 listens within 60 s: {seen.decode(errors='replace')}"
        c = snap7.Client()
        c.connect("127.0.0.1", 0, 1, port)
        counts = []
        for _ in range(20):                                   # the drum turns: HSC1_Count (%ID1000) rises
            counts.append(struct.unpack(">i", c.read_area(Area.PE, 0, 1000, 4))[0])
            time.sleep(0.25)
        c.write_area(Area.MK, 0, 72, bytearray(struct.pack(">i", 123456)))     # Count_Limit
        with pytest.raises(snap7.error.S7Error, match="0x03"):
            c.write_area(Area.MK, 0, 20, bytearray(4))                          # Drive_Output_Hz: read-only
        c.disconnect()
        assert counts[-1] > counts[0], counts
    finally:
        out, err = proc.communicate(timeout=60)
    records = [json.loads(x) for x in (tmp_path / "state" / "audit.jsonl").read_text().splitlines()]
    assert {"tag": "Count_Limit", "new": 123456, "result": "written"}.items() <= records[0].items()
    assert records[1]["result"] == "refused"
    assert "Traceback" not in err
