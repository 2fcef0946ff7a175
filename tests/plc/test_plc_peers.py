"""The peer program (issue 15) on our ladder runtime, awlsim and pyrung: what agrees, and what does not."""
from __future__ import annotations

import pytest

from plc.ladder.peers.program import SIGNALS, run_ours, stimulus


@pytest.fixture(scope="module")
def inputs():
    return stimulus(8000)


@pytest.fixture(scope="module")
def ours(inputs):
    rows, _ = run_ours(inputs)
    return rows


def test_the_stimulus_exercises_the_program(ours):
    for name in ("Motor", "Trip", "UpToSpeed", "Horn", "Idle", "StartLamp", "BatchDone", "Armed1", "Parts", "Starts"):
        i = SIGNALS.index(name)
        assert len({row[i] for row in ours}) > 1, name


def test_awlsim_agrees_on_every_scan(inputs, ours):
    pytest.importorskip("awlsim", reason="awlsim is an optional peer: pip install '.[peers]'")
    from plc.ladder.peers import awlsim_peer

    theirs, _ = awlsim_peer.run(inputs)
    assert [k for k, (a, b) in enumerate(zip(ours, theirs)) if a != b] == []


def test_pyrung_differs_only_in_its_timers_which_run_one_scan_ahead(inputs, ours):
    """pyrung's timers are done one scan early: it agrees, scan for scan, with ours on PTs one cycle shorter
    (its TP, a latch and a TON, ends a scan early for the same reason)."""
    pytest.importorskip("pyrung", reason="pyrung is an optional peer: pip install '.[peers]'")
    from plc.ladder.peers import pyrung_peer

    theirs, _ = pyrung_peer.run(inputs)
    timers = {SIGNALS.index(s) for s in ("UpToSpeed", "Horn", "Idle", "StartLamp")}
    differing = {i for a, b in zip(ours, theirs) for i in range(len(SIGNALS)) if a[i] != b[i]}
    assert differing and differing <= timers
    shifted, _ = run_ours(inputs, pt_shift_ms=10)
    assert [k for k, (a, b) in enumerate(zip(shifted, theirs)) if a != b] == []


def test_bench_peers_prints_each_runtime_and_the_ratios():
    from plc.ladder.peers.bench import measure

    figures = measure(300)
    assert figures["ours_us_per_scan"] > 0 and figures["scans"] == 300
    for peer in ("pyrung", "awlsim", "awlsim_cython"):
        assert f"{peer}_us_per_scan" in figures
        assert figures[f"{peer}_us_per_scan"] is None or figures[f"{peer}_ratio"] > 0
        assert figures[f"{peer}_us_per_scan"] is not None or figures[f"{peer}_why"]
        assert (figures[f"{peer}_us_per_scan"] is None) == (peer in figures["peers_not_measured"])
