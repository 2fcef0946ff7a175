"""`camdrum run` end to end: the virtual embedded default, and real time over a pty pair."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from job.run_cli import main

REPO = Path(__file__).resolve().parents[2]


def test_camdrum_run_json_virtual(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # from any folder: programs and tags are package data
    out = tmp_path / "summary.json"
    assert main(["--json", str(out), "-q"]) == 0
    summary = json.loads(out.read_text())
    assert summary["completed"] is True
    assert summary["rotations"] >= summary["count_limit"] == 47
    assert [s["speed_kmh_wanted"] for s in summary["steps"]] == [12, 18, 20, 25, 35, 40, 45]
    assert all(abs(s["speed_kmh_reached"] - s["speed_kmh_wanted"]) < 0.04 for s in summary["steps"])
    assert [s["rotations"] for s in summary["steps"]] == [4, 5, 5, 6, 8, 9, 10]
    assert [s["reason"] for s in summary["stops"]] == ["count limit"]
    assert summary["modbus"]["transactions"] > 100 and summary["modbus"]["by_status"]["16#0000"] > 100
    from plc.trace import read_trace
    header, records = read_trace(tmp_path / "camdrum-out" / "trace")    # the compact trace, by default
    assert header["kind"] == "header" and records[0]["kind"] == "startup"
    assert summary["trace"]["records"] == len(records) and summary["trace"]["dropped_records"] == 0


def test_camdrum_run_is_deterministic(tmp_path):
    runs = []
    for i in range(2):
        out = tmp_path / f"s{i}.json"
        assert main(["--json", str(out), "-q", "--no-trace"]) == 0
        s = json.loads(out.read_text())
        s.pop("wall_time_s")
        runs.append(s)
    assert runs[0] == runs[1]


def test_scripted_actions_from_the_command_line(tmp_path):
    out = tmp_path / "s.json"
    code = main(["--json", str(out), "-q", "--no-trace", "--timeout", "20",
                 "--at", "t=0.1s:press Init", "--at", "t=0.4s:press Program", "--at", "t=0.7s:press Start",
                 "--at", "n=6:press Stop"])
    summary = json.loads(out.read_text())
    assert code == 1 and summary["completed"] is False
    assert summary["stops"][0]["reason"] == "stop button"
    assert summary["ended_by"] == "timeout" and summary["time_limit"] == {"s": 20.0, "by": "--timeout"}


def test_the_summary_says_what_ended_the_run(tmp_path, capsys):
    """Issue 27 item 4: a run cut short by --timeout says so; a completed one says nothing more."""
    out = tmp_path / "camdrum-out" / "s.json"              # a folder that is not there yet is made
    assert main(["--json", str(out), "-q", "--no-trace", "--plant", "standin", "--timeout", "5"]) == 1
    summary = json.loads(out.read_text())
    assert summary["ended_by"] == "timeout" and summary["plc_time_s"] == 5.0
    assert "completed: no — ended by --timeout after 5 s; rotations " in capsys.readouterr().out
    assert main(["--json", str(out), "-q", "--no-trace", "--plant", "standin"]) == 0
    summary = json.loads(out.read_text())
    assert summary["ended_by"] == "completed" and summary["time_limit"]["by"] == "estimate"
    assert "completed: yes; rotations " in capsys.readouterr().out


def test_actions_file_and_bad_input_name_the_place(tmp_path, capsys):
    bad = tmp_path / "a.yaml"
    bad.write_text("actions:\n  - {at: 1s, press: Start}\n  - {at: 2s}\n")
    assert main(["-q", "--no-trace", "--actions", str(bad)]) == 2
    assert f"{bad}:3" in capsys.readouterr().err
    assert main(["-q", "--no-trace", "--at", "whenever:press Start"]) == 2
    assert "expected 't=<time>" in capsys.readouterr().err
    prog = tmp_path / "p.yaml"
    prog.write_text("name: p\nsteps:\n  - {speed_kmh: 30, rotations: 5}\n")
    assert main(["-q", "--no-trace", str(prog)]) == 2
    err = capsys.readouterr().err
    assert f"{prog}:3" in err and "steps.0.speed_kmh" in err


@pytest.mark.serial
@pytest.mark.subprocess
def test_camdrum_run_realtime_over_a_pty_pair(tmp_path):
    prog = tmp_path / "short.yaml"
    prog.write_text("name: short\nsteps:\n  - {speed_kmh: 45, rotations: 2}\n")
    out = tmp_path / "s.json"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    proc = subprocess.run([sys.executable, "-m", "camdrum.cli", "run", str(prog), "--realtime", "-q",
                           "--no-trace", "--json", str(out), "--timeout", "25"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads(out.read_text())
    assert summary["completed"] and summary["rotations"] >= 2
    assert summary["modbus"]["by_status"].get("16#0000", 0) > 20


@pytest.mark.parametrize("fault", ["overrun", "exception"])
def test_a_cpu_that_goes_to_stop_mid_run_is_said_in_the_summary(fault):
    """Two overruns in one cycle (S7: STOP) or a network that raises: the run ends, and the summary says so."""
    from job.run_cli import format_summary
    from job.session import build_session

    session = build_session("demo", plant="standin")
    session.step()                      # the first scan compiles the ladder networks
    net = session.cpu.program.networks[26]
    original = net.run

    def hang_after_3s(s):
        original(s)
        if session.elapsed_s >= 3.0:
            if fault == "overrun":
                session.cpu.clock.consume(400_000_000)      # 400 ms in one cycle, over 2 × 150 ms
            else:
                raise ZeroDivisionError("division by zero")

    net.run = hang_after_3s
    try:
        assert session.run_program(timeout_s=20.0) is False
    finally:
        session.close()
    summary = session.summary()
    assert summary["cpu"]["mode"] == "STOP"
    assert 3.0 <= summary["cpu"]["stopped_at_s"] < 3.5
    expected = "maximum cycle time 150 ms exceeded twice" if fault == "overrun" else "division by zero"
    assert expected in summary["cpu"]["stop_reason"]
    text = format_summary(summary)
    assert summary["ended_by"] == "cpu_stop"
    assert f"completed: no — ended by the CPU in STOP at {summary['cpu']['stopped_at_s']:.1f} s; " in text
    assert f"CPU in STOP at {summary['cpu']['stopped_at_s']:.1f} s: " in text and expected in text
    assert "CHECK THAT THE DRUM HAS STOPPED" in text
