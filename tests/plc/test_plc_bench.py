"""The benchmark's parts run and measure what they claim (no speed is asserted here)."""
import json

from plc import bench
from plc.instructions import CTU, R_TRIG, TON


def test_synthetic_program_has_29_networks_of_mixed_instructions():
    program = bench.synthetic_program()
    assert len(program) == 29
    net = program.networks[0]
    assert isinstance(net.ton, TON) and isinstance(net.edge, R_TRIG) and isinstance(net.ctu, CTU)
    types = {t.type for t in bench.synthetic_tags()}
    assert {"Bool", "Int", "Real"} <= types


def test_virtual_and_traced_runs_return_one_time_per_scan(tmp_path):
    assert len(bench.virtual(30)) == 30
    path = tmp_path / "b.jsonl"
    times = bench.virtual(30, str(path))
    assert len(times) == 30 and all(t > 0 for t in times)
    lines = path.read_text().splitlines()
    assert len(lines) == 32 and json.loads(lines[-1])["scan"] == 30


def test_realtime_lateness_is_measured_against_the_grid():
    lateness = bench.realtime(5, cycle_ms=1)
    assert len(lateness) == 5 and lateness[0] == 0 and all(x >= 0 for x in lateness)
