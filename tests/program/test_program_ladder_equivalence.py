"""The ladder networks give the traces of the Python modules they replace (issue 15), record by record.

Kept while `networks/legacy/` exists. Both programs run in lockstep on the same
emulated drive and plant (`networks.legacy.equivalence.Twin`); every trace record
must be the same canonical JSON: per network the tags read and written with their
values, the Modbus replies, outputs, changed tags. The random action sequences are
the interlock properties' own strategy (`SCENARIO` of test_program_interlocks.py),
whatever those properties go on to assert about them.
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

from networks.legacy import build_legacy_program
from networks.legacy.equivalence import run_program, run_scenario
from networks.program_file import TestProgram, shipped_programs


def _interlock_module():
    path = Path(__file__).with_name("test_program_interlocks.py")
    spec = importlib.util.spec_from_file_location("_interlocks_for_equivalence", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module            # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


SCENARIO = _interlock_module().SCENARIO
PROGRAM = TestProgram(name="test", steps=[{"speed_kmh": 45, "rotations": 10}, {"speed_kmh": 25, "rotations": 5}])


@pytest.mark.parametrize("name", sorted(shipped_programs()))
def test_every_shipped_program_gives_the_same_trace(name):
    twin = run_program(name, seconds=40 if name == "demo" else 8)
    assert twin.difference is None, str(twin.difference)
    assert twin.scans > 700


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenario=SCENARIO)
def test_the_interlock_properties_random_sequences_give_the_same_trace(scenario):
    twin = run_scenario(PROGRAM, scenario)
    assert twin.difference is None, str(twin.difference)
    assert twin.scans > 100


@pytest.mark.parametrize("scenario", [
    [(1.0, ("refuse_write",)), (0.0, ("press", "Start_Button"))],   # a second start: the drive runs, a write fault
    [(0.0, ("press", "Stop_Button")), (1.0, ("refuse_write",)), (0.0, ("press", "Start_Button"))],  # a refused start
], ids=["running", "stopped"])
def test_a_refused_write_gives_the_same_trace(scenario):
    twin = run_scenario(PROGRAM, scenario)
    assert twin.difference is None, str(twin.difference)
    assert twin.ladder.cpu.read("Stop_Write_Fault") == (len(scenario) == 2)
    assert twin.ladder.cpu.read("Start_Refused") == (len(scenario) == 3)


def test_a_change_in_one_network_is_found_at_its_scan_and_network():
    """The comparison can fail: a legacy network 29 with the motor fan cut off differs from scan one on."""
    from networks.legacy import n29_cooling_relays

    original = n29_cooling_relays.CoolingRelays.run

    def broken(self, s):
        original(self, s)
        if s["Motor_Fan"]:
            s["Motor_Casing_Fan"] = False
    n29_cooling_relays.CoolingRelays.run = broken
    try:
        twin = run_program("demo", seconds=3)
    finally:
        n29_cooling_relays.CoolingRelays.run = original
    assert twin.difference is not None and twin.difference.network == 29


def test_a_legacy_trace_replays_identically_on_the_ladder_program(tmp_path, tags):
    """plc.replay, the runtime's own oracle: the legacy program's trace, fed to the ladder program."""
    from unittest import mock

    from networks import main_job
    from networks.program import program_factory
    from plc.replay import replay

    trace = tmp_path / "legacy.jsonl"
    with mock.patch.object(main_job, "build_program", build_legacy_program):
        s = main_job.build_session("demo", tags=tags, trace=trace, actions=None)
    s.run_for(12)
    s.close()
    s.cpu.close()
    report = replay(trace, program_factory("demo"), tags)
    assert report.identical, str(report.difference)
    assert report.scans > 1000
