"""The compact trace behind `camdrum run`: killed at any moment it replays up to there; bounded; both formats replay alike."""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hmi.replay import Replay
from job.run_cli import main
from networks.program import program_factory
from plc.replay import replay
from plc.trace import open_trace, read_trace
from plc.trace_segments import INDEX_ROW

REPO = Path(__file__).resolve().parents[2]


def _indexed_records(trace: Path) -> int:
    """Records in the frames the writer has finished so far."""
    rows = [np.fromfile(f, INDEX_ROW, count=f.stat().st_size // INDEX_ROW.itemsize) for f in trace.glob("*.idx")]
    return int(sum(r["count"].sum() for r in rows))


def test_a_run_killed_with_sigkill_replays_up_to_where_it_was(tmp_path, tags):
    trace = tmp_path / "trace"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.Popen([sys.executable, "-m", "camdrum.cli", "run", "bench_10k", "--trace", str(trace),
                            "-q", "--timeout", "3000"], cwd=tmp_path, env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while _indexed_records(trace) < 1500 and time.monotonic() < deadline and run.poll() is None:
            time.sleep(0.05)
        time.sleep(random.uniform(0, 0.05))            # anywhere in a scan, a frame or a segment
        assert run.poll() is None, run.stderr.read().decode()
        run.send_signal(signal.SIGKILL)
    finally:
        run.kill()
        run.wait(timeout=10)
    assert run.returncode == -signal.SIGKILL
    header, records = read_trace(trace)
    assert len(records) >= 1500 and records[0]["kind"] == "startup"
    assert [r["scan"] for r in records[1:]] == list(range(1, len(records)))       # nothing lost but the last
    report = replay(trace, program_factory("bench_10k"), tags)
    assert report.identical, report.difference
    assert report.scans == len(records) - 1
    browser = Replay.load(trace)                     # and the browser replay opens it, at its very end
    last = browser.view(browser.last_step())
    assert last["record"] == len(records) - 1 and last["values"]["HSC1_Count"] >= 0


def test_a_bounded_run_keeps_the_newest_and_says_what_it_dropped(tmp_path, capsys):
    out = tmp_path / "s.json"
    trace = tmp_path / "t"
    assert main(["demo", "-q", "--plant", "standin", "--trace", str(trace), "--trace-max", "40k",
                 "--json", str(out)]) == 0
    kept = json.loads(out.read_text())["trace"]
    reader = open_trace(trace)
    assert kept["dropped_records"] == reader.first_record > 0 and kept["dropped_segments"] > 0
    assert reader.end_record == kept["first_record"] + kept["records"]
    assert sum(f.stat().st_size for f in trace.iterdir()) <= 40 * 1024 + 16 * 1024 + 4096
    assert "bounds dropped the oldest" in capsys.readouterr().out
    end = Replay.load(trace)
    node = end.why("Program_Completed")               # the why-walk works on what was kept
    assert node is not None and node["new"] is True


def test_bad_bounds_are_refused_with_exit_code_2(tmp_path, capsys):
    assert main(["demo", "-q", "--trace", str(tmp_path / "t"), "--trace-max", "lots"]) == 2
    assert "--trace-max 'lots': expected a size" in capsys.readouterr().err
    assert main(["demo", "-q", "--trace", str(tmp_path / "t.jsonl"), "--trace-keep", "2h"]) == 2
    assert "cannot be bounded" in capsys.readouterr().err
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine")
    assert main(["demo", "-q", "--trace", str(tmp_path / "mine")]) == 2
    assert "refusing to write a trace into it" in capsys.readouterr().err
    assert (tmp_path / "mine" / "notes.txt").read_text() == "mine"


def test_both_formats_replay_a_run_alike_and_report_the_same_first_difference(h, tags, tmp_path):
    reports = {}
    for name in ("t.jsonl", "t"):
        s = h.session(tags, "demo", trace=tmp_path / name)
        h.start_program(s)
        s.run_for(3)
        s.cpu.close()
        same = replay(tmp_path / name, program_factory("demo"), tags)
        assert same.identical and same.scans == s.cpu.scan_count
        reports[name] = replay(tmp_path / name, program_factory(h.program((45, 3))), tags).difference
    assert reports["t"] is not None and reports["t"] == reports["t.jsonl"]


def test_a_disk_that_fills_ends_the_trace_not_the_run(tmp_path):
    """A run whose trace cannot grow past 60 kB (a file-size limit, as a full disk): it runs to the end,
    says where the trace stopped, and the trace replays up to there."""
    resource = pytest.importorskip("resource")
    trace, out = tmp_path / "trace", tmp_path / "s.json"

    def small_disk():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)             # EFBIG, not a killed process
        resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))

    run = subprocess.run([sys.executable, "-m", "camdrum.cli", "run", "--plant", "standin", "--trace", str(trace),
                          "--json", str(out)], cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(REPO)},
                         preexec_fn=small_disk, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "Traceback" not in run.stderr, run.stderr
    assert "warning: trace" in run.stderr and "the run goes on without a trace" in run.stderr
    summary = json.loads(out.read_text())
    assert summary["completed"] and summary["trace"]["error"].startswith("stopped at scan")
    assert "INCOMPLETE, stopped at scan" in run.stdout
    reader = open_trace(trace)
    assert 100 < reader.end_record == summary["trace"]["records"] < summary["scans"]
    report = replay(trace, program_factory("demo"))
    assert report.identical and report.scans == reader.end_record - 1


def test_a_trace_that_cannot_be_written_is_refused_at_start(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main(["-q", "--trace", str(tmp_path / "file" / "trace")]) == 2
    err = capsys.readouterr().err
    assert "--trace" in err and "cannot write a trace there" in err and "Traceback" not in err
    assert main(["-q", "--no-trace", "--trace-max", "1G"]) == 2
    assert "--no-trace writes no trace" in capsys.readouterr().err


def test_a_new_run_keeps_the_last_trace_and_a_refused_one_touches_nothing(tmp_path, capsys):
    """The 3 a.m. stop survives the morning's restart (and a mistyped one before it)."""
    trace = tmp_path / "trace"
    run = ["--plant", "standin", "--trace", str(trace)]
    assert main([*run, "--timeout", "2"]) == 1
    first = open_trace(trace).end_record
    assert main([*run, "--timeout", "1", "--rotations", "sometimes"]) == 2          # refused before it started
    assert open_trace(trace).end_record == first and not (tmp_path / "trace.previous").exists()
    capsys.readouterr()
    assert main([*run, "--timeout", "3"]) == 1
    assert f"the previous run's trace is kept as {trace}.previous" in capsys.readouterr().err
    assert open_trace(tmp_path / "trace.previous").end_record == first
    second = open_trace(trace).end_record
    assert main([*run, "-q", "--timeout", "1"]) == 1                                 # one generation is kept
    assert open_trace(tmp_path / "trace.previous").end_record == second > first
    jsonl = ["--plant", "standin", "-q", "--timeout", "1", "--trace", str(tmp_path / "t.jsonl")]
    assert main(jsonl) == 1 and main(jsonl) == 1
    assert len(read_trace(tmp_path / "t.previous.jsonl")[1]) == len(read_trace(tmp_path / "t.jsonl")[1])


def test_what_is_in_the_way_of_the_previous_trace_is_refused_not_deleted(tmp_path, capsys):
    trace = tmp_path / "trace"
    assert main(["--plant", "standin", "-q", "--timeout", "1", "--trace", str(trace)]) == 1
    (tmp_path / "trace.previous").mkdir()
    (tmp_path / "trace.previous" / "mine.txt").write_text("mine")
    assert main(["--plant", "standin", "-q", "--timeout", "1", "--trace", str(trace)]) == 2
    assert "in the way of keeping the previous run's trace" in capsys.readouterr().err
    assert (tmp_path / "trace.previous" / "mine.txt").read_text() == "mine" and open_trace(trace).end_record > 0
