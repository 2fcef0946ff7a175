"""Reading recordings: units, ISO timestamps, trimming, and errors that name file, line and column."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from discovery.io import (
    DataError,
    conditions_from_name,
    read_recording,
    trim_steady,
    valving_of,
)


def test_run_csv_in_si_and_time_in_ns(write_csv):
    p = write_csv("run.csv", "time_s,travel_mm,sprung_m\n0.0,1.5,0.01\n0.002,2.5,0.02\n0.004,3.0,0.03\n")
    rec = read_recording(p)
    assert rec.kind == "run"
    assert rec.t_ns.tolist() == [0, 2_000_000, 4_000_000]
    np.testing.assert_allclose(rec.channels["travel"], [0.0015, 0.0025, 0.003])
    assert rec.rate_hz == pytest.approx(500.0)


def test_force_and_displacement_make_a_dyno_recording(write_csv):
    p = write_csv("d.csv", "Timestamp,Force (V),Force (N),Displacement (mm),Temperature (C)\n"
                  "2025-11-14 19:15:18.706515,0.1,10,12.5,24.5\n"
                  "2025-11-14 19:15:18.709848,0.1,11,12.6,24.6\n"
                  "2025-11-14 19:15:18.713182,0.1,12,12.7,24.7\n")
    rec = read_recording(p)
    assert rec.kind == "dyno"
    assert rec.t_ns[1] - rec.t_ns[0] == 3_333_000
    np.testing.assert_allclose(rec.channels["displacement"], [0.0125, 0.0126, 0.0127])
    assert set(rec.channels) == {"force", "displacement", "temperature"}


def test_missing_column_is_named(write_csv):
    p = write_csv("bad.csv", "time_s,speed_m\n0,1\n1,2\n2,3\n")
    with pytest.raises(DataError) as e:
        read_recording(p)
    assert "bad.csv" in str(e.value) and "travel_m" in str(e.value) and e.value.line == 1


def test_non_monotonic_time_names_the_line(write_csv):
    p = write_csv("t.csv", "time_s,travel_m\n0.0,0\n0.1,0\n0.3,0\n0.2,0\n0.4,0\n")
    with pytest.raises(DataError) as e:
        read_recording(p)
    assert e.value.line == 5 and e.value.column == "time_s"
    assert "line 5" in str(e.value)


def test_unit_that_does_not_fit(write_csv):
    p = write_csv("u.csv", "time_s,Force (mm),Displacement (mm)\n0,1,2\n1,1,2\n2,1,2\n")
    with pytest.raises(DataError) as e:
        read_recording(p)
    assert e.value.column == "Force (mm)" and "does not fit" in str(e.value)


def test_bad_number_names_line_and_column(write_csv):
    p = write_csv("n.csv", "time_s,travel_m\n0,0\n1,abc\n2,0\n")
    with pytest.raises(DataError) as e:
        read_recording(p)
    assert (e.value.line, e.value.column) == (3, "travel_m")


def test_file_name_conditions():
    c = conditions_from_name("t1_3_3_24_24_s5_n100_100psi_with_heat_gun.csv")
    assert c["speed_m_per_s"] == pytest.approx(0.127)
    assert c["gas_pressure_Pa"] == pytest.approx(689475.7, rel=1e-6)
    assert c["heat_gun"] == 1.0 and c["cycles"] == 100
    assert valving_of("t1_3_3_24_24_s5_n100_100psi.csv") == "3_3_24_24"


def _ramped_dyno(write_csv, rampup_s, stop_s, freq=1.0, rate=300.0, steady_s=8.0):
    """A scotch-yoke stroke whose speed ramps up, holds, and ramps down: run-up and stop."""
    total = rampup_s + steady_s + stop_s
    t = np.arange(0, total, 1 / rate)
    env = np.clip(np.minimum(t / rampup_s, (total - t) / stop_s), 0, 1)
    phase = 2 * np.pi * freq * np.cumsum(env) / rate
    x = 31.0 + 18.6 * np.sin(phase)
    f = 100 * np.cos(phase) * env
    rows = "\n".join(f"{a:.5f},{b:.4f},{c:.4f}" for a, b, c in zip(t, f, x))
    return write_csv("ramp.csv", "time_s,Force (N),Displacement (mm)\n" + rows + "\n")


@settings(max_examples=8, deadline=None)
@given(rampup=st.floats(0.5, 2.0), stop=st.floats(0.5, 2.0))
def test_trim_drops_run_up_and_stop(tmp_path_factory, rampup, stop):
    d = tmp_path_factory.mktemp("trim")

    def write(name: str, text: str):
        (d / name).write_text(text)
        return d / name
    rec = read_recording(_ramped_dyno(write, rampup, stop))
    cut = trim_steady(rec)
    start = cut.t_ns[0] * 1e-9 - rec.t_ns[0] * 1e-9
    end = cut.t_ns[-1] * 1e-9 - rec.t_ns[0] * 1e-9
    total = rampup + 8.0 + stop
    # the kept part starts after ~90 % of the run-up and ends before the stop; whole cycles only
    assert start >= 0.85 * rampup
    assert end <= total - 0.85 * stop
    assert end - start >= 6.0
