"""A recorded run replays identically without drive or link: the Modbus replies come from the trace."""
from __future__ import annotations

from networks.program import program_factory
from plc.replay import replay


def test_trace_of_a_run_replays_identically(h, tags, tmp_path):
    trace = tmp_path / "t.jsonl"
    s = h.session(tags, "demo", trace=trace)
    h.start_program(s)
    s.run_for(4)
    assert s.port.link.stats.transactions > 20
    report = replay(trace, program_factory("demo"), tags)
    assert report.identical, report.difference
    assert report.scans == s.cpu.scan_count


def test_replay_notices_a_different_program(h, tags, tmp_path):
    trace = tmp_path / "t.jsonl"
    s = h.session(tags, "demo", trace=trace)
    h.start_program(s)
    s.run_for(3)
    report = replay(trace, program_factory(h.program((45, 3))), tags)
    assert not report.identical
