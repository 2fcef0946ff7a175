"""IEC timers against their documented behaviour, sampled at random scan times."""
from types import SimpleNamespace

import pytest
from hypothesis import given, settings, strategies as st

from plc.instructions import TOF, TON, TONR, TP

SETTINGS = settings(max_examples=80, deadline=None)
MS = 1_000_000
# a run: (milliseconds since the previous scan, IN) per scan
runs = st.lists(st.tuples(st.integers(0, 40), st.booleans()), min_size=1, max_size=60)
pts = st.integers(0, 100)


def drive(timer, run, **kw):
    s, t, out = SimpleNamespace(now_ns=0), 0, []
    for dt, level in run:
        t += dt
        s.now_ns = t * MS
        q = timer(s, IN=level, **kw)
        assert q == timer.Q
        out.append((t, level, timer.Q, timer.ET))
    return out


@SETTINGS
@given(runs, pts)
def test_ton_is_on_after_pt_and_resets_when_in_falls(run, pt):
    since = None
    for t, level, q, et in drive(TON(), run, PT=pt):
        since = (since if since is not None else t) if level else None
        if level:
            assert q == (t - since >= pt) and et == min(pt, t - since)
        else:
            assert (q, et) == (False, 0)


@SETTINGS
@given(runs, pts)
def test_tof_holds_q_for_pt_after_in_falls_and_resets_when_in_rises(run, pt):
    fell, was_on = None, False
    for t, level, q, et in drive(TOF(), run, PT=pt):
        if level:
            fell, was_on = None, True
            assert (q, et) == (True, 0)
        else:
            if was_on and fell is None:
                fell = t
            if fell is None:
                assert (q, et) == (False, 0)
            else:
                assert q == (t - fell < pt) and et == min(pt, t - fell)


@SETTINGS
@given(runs, pts)
def test_tp_pulse_is_not_retriggerable_and_deaf_to_in(run, pt):
    start, prev = None, False
    for t, level, q, et in drive(TP(), run, PT=pt):
        if start is not None and t - start >= pt:
            start = None
        if start is None and level and not prev:
            start = t
        if start is not None and t - start < pt:
            assert q and et == t - start
        else:
            assert not q and et == (pt if level else 0)
        prev = level


@SETTINGS
@given(st.lists(st.tuples(st.integers(0, 40), st.booleans(), st.booleans()), min_size=1, max_size=60), pts)
def test_tonr_accumulates_and_keeps_its_time(run, pt):
    timer, s, t = TONR(), SimpleNamespace(now_ns=0), 0
    total, prev_t, prev_in = 0, 0, False
    for dt, level, reset in run:
        t += dt
        s.now_ns = t * MS
        timer(s, IN=level, R=reset, PT=pt)
        if reset:
            total, prev_in = 0, False
            assert (timer.Q, timer.ET) == (False, 0)
        else:
            if prev_in:
                total += t - prev_t
            prev_in = level
            assert timer.ET == min(total, pt) and timer.Q == (total >= pt)
        prev_t = t


def test_tp_examples():
    s, tp = SimpleNamespace(now_ns=0), TP()
    assert tp(s, IN=True, PT=100)
    s.now_ns = 30 * MS
    assert tp(s, IN=False, PT=100) and tp.ET == 30          # IN falling mid-pulse: still on
    s.now_ns = 60 * MS
    assert tp(s, IN=True, PT=100)                          # new edge mid-pulse: ignored...
    s.now_ns = 100 * MS
    assert not tp(s, IN=True, PT=100) and tp.ET == 100     # ...the pulse still ends at 100 ms
    s.now_ns = 150 * MS
    assert not tp(s, IN=False, PT=100) and tp.ET == 0


def test_negative_pt_is_refused():
    with pytest.raises(ValueError):
        TON()(SimpleNamespace(now_ns=0), IN=True, PT=-1)
