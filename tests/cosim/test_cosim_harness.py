"""The bench under a harness: stepping, sync points, tags, pacing, freeze/resume, snapshot and restore.

The peer of a restored run is a run that was never interrupted: a second bench built the same
way and scanned straight through. A continuation from a snapshot must give its trace, record
for record, bit for bit, even when the snapshot fell in the middle of a Modbus transaction and
a different future was explored between the snapshot and the restore.
"""
from __future__ import annotations

import time

import pytest

from job.harness import Harness
from job.session import Timing
from networks.n03_05_send_logic import WRITING
from networks.program_file import TestProgram

TIMING = Timing(cycle_ms=20.0)
SHORT = TestProgram(name="short", steps=[{"speed_kmh": 12.0, "rotations": 20}])
"""One slow step."""


def bench(plant: str = "standin", trace: bool = True) -> Harness:
    """The demo on the stand-in, or a short program on the suspension plant run by its kernel
    (numpy state, no tables)."""
    if plant == "standin":
        return Harness.build("demo", plant=plant, trace=trace, timing=TIMING)
    from drive_sim.plant.drum_plant import DrumPlant

    return Harness.build(SHORT, plant=DrumPlant(mode="stepped"), trace=trace, timing=TIMING)


def in_write(h: Harness) -> bool:
    """A drive write is on the wire: the program owns the bus for writing and the master is busy."""
    return h.read("Bus_Owner") == WRITING and h.read("MB_BUSY")


@pytest.mark.parametrize("plant", ["standin", "suspension"])
def test_a_restored_run_gives_the_uninterrupted_runs_trace_bit_for_bit(plant):
    straight = bench(plant)
    straight.run_until(in_write, max_cycles=2000)
    at = straight.session.cpu.scan_count
    straight.step(300)
    expected = straight.trace_records[at + 1:]      # the header is record 0, scan k is record k

    h = bench(plant)
    assert h.run_until(in_write, max_cycles=2000)   # a write to the drive in flight at the snapshot
    assert h.session.cpu.scan_count == at
    snap = h.snapshot()
    assert h.session.port.link.busy                 # the link holds the request (and its timing)
    h.write("Stop_Button", True)                    # another future first: the stop button pressed
    h.step(300)
    assert h.trace_records[at + 1:] != expected
    h.restore(snap)
    assert len(h.trace_records) == snap.trace_position and h.session.cpu.now_ns == snap.t_ns
    h.step(300)
    assert h.trace_records[at + 1:] == expected
    assert h.session.io.state == straight.session.io.state      # the plant and drive where the peer's are
    assert h.session.drive.output_hz == straight.session.drive.output_hz


def test_many_branches_from_one_snapshot_each_give_the_same_trace():
    h = bench(trace=True)
    h.step(120)
    snap = h.snapshot()
    runs = []
    for _ in range(3):
        h.restore(snap)
        h.step(80)
        runs.append(h.trace_records[snap.trace_position:])
    assert runs[0] == runs[1] == runs[2] and len(runs[0]) == 80


def test_step_run_until_and_the_cycle_end_callback():
    h = bench(trace=False)
    seen = []
    assert h.step(5, on_cycle_end=lambda b: seen.append(b.session.cpu.scan_count)) == 5
    assert seen == [1, 2, 3, 4, 5]
    active = h.run_until(lambda b: b.read("Program_Active"), max_cycles=500,
                         on_cycle_end=lambda b: seen.append(b.read("Program_Active")))
    assert active and seen[-1] is True and seen[-2] is False      # stopped at the first cycle it held
    assert not h.run_until(lambda b: b.read("Program_Completed"), max_cycles=3)


def test_read_and_write_tags_by_name():
    h = bench(trace=False)
    h.step(2)
    h.write("Count_Limit", 1234)                # a watch-table modify: any tag, at the next cycle
    assert h.read("Count_Limit") != 1234
    h.step(1)
    assert h.read("Count_Limit") == 1234
    with pytest.raises(Exception, match="No_Such_Tag"):
        h.write("No_Such_Tag", 1)


def test_time_scale_is_checked_and_paces_the_scan():
    with pytest.raises(ValueError, match="time_scale 200"):
        bench(trace=False).time_scale = 200
    h = bench(trace=False)
    h.time_scale = 10.0
    started = time.monotonic()
    h.run_for(0.5)                              # 0.5 s of PLC time at x10: at least 50 ms of wall time
    assert time.monotonic() - started >= 0.05 - 0.002
    assert h.elapsed_s == pytest.approx(0.5, abs=0.021)


def test_freeze_and_resume():
    h = bench(trace=False)
    h.time_scale = 100.0
    h.resume()
    with pytest.raises(RuntimeError, match="freeze"):
        h.step()
    with pytest.raises(RuntimeError, match="freeze"):
        h.snapshot()
    deadline = time.monotonic() + 10
    while h.session.cpu.scan_count < 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    h.freeze()
    assert h.frozen
    frozen_at = h.session.cpu.scan_count
    assert frozen_at >= 3
    time.sleep(0.05)
    assert h.session.cpu.scan_count == frozen_at    # frozen: nothing scans
    h.step(2)
    assert h.session.cpu.scan_count == frozen_at + 2


def test_a_trace_on_disk_is_refused(tmp_path):
    from job.session import build_session

    session = build_session("demo", plant="standin", trace=tmp_path / "t.jsonl")
    with pytest.raises(ValueError, match="trace in memory"):
        Harness(session)
    session.cpu.close()
