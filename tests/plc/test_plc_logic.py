"""Edges, flip-flops, counters, moves and scaling, and the HSC, against their documented behaviour."""
import math
from types import SimpleNamespace

import pytest
from hypothesis import given, settings, strategies as st

from plc.instructions import (CMP, CTD, CTU, CTUD, F_TRIG, HSC, IN_RANGE, LIMIT, MOVE, N, NORM_X,
                              OUT_RANGE, P, R_TRIG, RS, SCALE_X, SR)
from plc.instructions.counters import LIMITS
from plc.memory import Memory
from plc.tags import Symbols, TagTable

SETTINGS = settings(max_examples=80, deadline=None)
S = SimpleNamespace(now_ns=0)
levels = st.lists(st.booleans(), min_size=1, max_size=80)


@SETTINGS
@given(levels)
def test_r_trig_and_f_trig_are_true_for_exactly_one_scan_per_edge(clk):
    r, f = R_TRIG(), F_TRIG()
    prev = False
    for level in clk:
        assert r(S, CLK=level) == (level and not prev)
        assert f(S, CLK=level) == (prev and not level)
        prev = level
    rises = sum(1 for a, b in zip([False] + clk, clk) if b and not a)
    r2 = R_TRIG()
    assert sum(r2(S, CLK=level) for level in clk) == rises


@SETTINGS
@given(levels)
def test_p_and_n_contacts_keep_their_memory_bit_in_memory(clk):
    table = TagTable.from_text('tags:\n  - {name: PM, address: "%M3.0", type: Bool}\n'
                               '  - {name: NM, address: "%M3.1", type: Bool}\n')
    s = Symbols(table, table.memory())
    prev = False
    for level in clk:
        assert P(s, level, "PM") == (level and not prev)
        assert N(s, level, "NM") == (prev and not level)
        assert s["PM"] == level == s["NM"]
        prev = level


@pytest.mark.parametrize("s_in, r_in, before, sr, rs", [
    (False, False, True, True, True), (True, False, False, True, True),
    (False, True, True, False, False), (True, True, False, False, True), (True, True, True, False, True),
])
def test_sr_is_reset_dominant_and_rs_set_dominant(s_in, r_in, before, sr, rs):
    a, b = SR(), RS()
    a.Q = b.Q = before
    assert a(S, S=s_in, R1=r_in) is sr
    assert b(S, R=r_in, S1=s_in) is rs


counter_types = st.sampled_from(sorted(LIMITS))


@SETTINGS
@given(counter_types, st.lists(st.tuples(st.booleans(), st.booleans()), max_size=80), st.integers(-5, 20))
def test_ctu_counts_rising_edges_until_reset(type_name, steps, pv):
    c, prev, expected = CTU(type_name), False, 0
    for cu, reset in steps:
        c(S, CU=cu, R=reset, PV=pv)
        expected = 0 if reset else expected + (cu and not prev)
        prev = cu
        assert c.CV == expected and c.Q == (expected >= pv)


@SETTINGS
@given(counter_types)
def test_counters_stop_at_their_type_limits(type_name):
    lo, hi = LIMITS[type_name]
    up, down = CTU(type_name), CTD(type_name)
    up.CV, down.CV = hi - 1, lo + 1
    for level in (True, False, True, False, True):
        up(S, CU=level, PV=hi)
        down(S, CD=level, PV=0)
    assert up.CV == hi and up.Q
    assert down.CV == lo and down.Q == (lo <= 0)
    ud = CTUD(type_name)
    ud.CV = hi
    ud(S, CU=True, PV=hi)
    assert ud.CV == hi and ud.QU


@SETTINGS
@given(st.lists(st.tuples(st.booleans(), st.booleans(), st.booleans(), st.booleans()), max_size=80),
       st.integers(-3, 10))
def test_ctud(steps, pv):
    c, pcu, pcd, cv = CTUD(), False, False, 0
    for cu, cd, reset, load in steps:
        c(S, CU=cu, CD=cd, R=reset, LD=load, PV=pv)
        up, down = cu and not pcu, cd and not pcd
        cv = 0 if reset else pv if load else cv + (up and not down) - (down and not up)
        pcu, pcd = cu, cd
        assert c.CV == cv and c.QU == (cv >= pv) and c.QD == (cv <= 0)


@SETTINGS
@given(counter_types, st.lists(st.tuples(st.booleans(), st.booleans()), max_size=80), st.integers(0, 20))
def test_ctd_counts_falling_to_its_minimum_and_loads_pv(type_name, steps, pv):
    lo, _ = LIMITS[type_name]
    c, prev, expected = CTD(type_name), False, 0
    for cd, load in steps:
        c(S, CD=cd, LD=load, PV=pv)
        expected = pv if load else max(lo, expected - (cd and not prev))
        prev = cd
        assert c.CV == expected and c.Q == (expected <= 0)


@SETTINGS
@given(st.lists(st.tuples(st.booleans(), st.booleans()), max_size=40))
def test_flip_flops_hold_between_commands(steps):
    sr, rs, state_sr, state_rs = SR(), RS(), False, False
    for set_, reset in steps:
        state_sr = False if reset else True if set_ else state_sr
        state_rs = True if set_ else False if reset else state_rs
        assert sr(S, S=set_, R1=reset) is state_sr and rs(S, R=reset, S1=set_) is state_rs


def test_ctd_loads_and_counts_down():
    c = CTD()
    c(S, CD=False, LD=True, PV=2)
    assert c.CV == 2 and not c.Q
    c(S, CD=True, PV=2)
    c(S, CD=False, PV=2)
    c(S, CD=True, PV=2)
    assert c.CV == 0 and c.Q


def test_unknown_counter_type():
    with pytest.raises(ValueError):
        CTU("Real")


finite = st.floats(-1e6, 1e6, allow_nan=False)


@SETTINGS
@given(finite, finite, finite)
def test_norm_x_and_scale_x_are_inverse(lo, value, hi):
    if abs(hi - lo) < 1e-3:
        return
    n = NORM_X(lo, value, hi)
    assert math.isclose(SCALE_X(lo, n, hi), value, rel_tol=1e-9, abs_tol=1e-6)
    if min(lo, hi) <= value <= max(lo, hi):
        assert -1e-12 <= n <= 1 + 1e-12


def test_norm_x_refuses_empty_range():
    with pytest.raises(ValueError):
        NORM_X(5, 5, 5)


@SETTINGS
@given(st.integers(-100, 100), st.integers(-100, 100), st.integers(-100, 100))
def test_limit_and_ranges(mn, value, mx):
    out = LIMIT(mn, value, mx)
    if mn <= mx:
        assert mn <= out <= mx and (out == value) == IN_RANGE(mn, value, mx)
        assert OUT_RANGE(mn, value, mx) != IN_RANGE(mn, value, mx)
    else:
        assert out == value
    assert MOVE(value) == value
    assert CMP(value, "<>", mn) == (value != mn) and CMP(value, ">=", mx) == (value >= mx)
    with pytest.raises(ValueError):
        CMP(value, "=>", mx)


@SETTINGS
@given(st.integers(-2**31, 2**31 - 1), st.integers(0, 5000))
def test_hsc_counts_pulses_and_rolls_over_as_dint(start, n):
    h = HSC("HSC1", count=start)
    h.pulses(n)
    expected = (start + n + 2**31) % 2**32 - 2**31
    assert h.count == expected
    mem = Memory()
    h.publish(mem.areas["I"])
    assert mem.read("%ID1000", "DInt") == expected


def test_hsc_counts_rising_edges_only_and_rolls_over():
    h = HSC("HSC1", count=2**31 - 2)
    for level in (True, True, False, True, False, False, True):
        h.edge(level)
    assert h.count == -2**31 + 1
    assert HSC("HSC2").address.byte == 1004
    with pytest.raises(ValueError):
        HSC("X", address="%MD0")
