"""`camdrum bench runtime`: how fast the scan is, traced and untraced, and how steady in real time.

A synthetic program of 29 networks, each about ten instructions of mixed kind (bit
logic, a timer, an edge, a counter, word moves and compares, Real scaling), runs:

1. in virtual time, tracing off: median wall time per scan (target <= 100 us), with the
   networks written in Python and declared as ladder rungs (`ladder_scan_us_median`);
2. the same with tracing to a compact trace (and, for comparison, to JSON Lines):
   the ratio to 1 (target <= 3x); the three CPUs take turns of 250 scans, so that
   load from other processes falls on all of them alike;
3. in real time at a 10 ms minimum cycle over 3000 cycles (30 s; ``--quick``: 300):
   cycle-start jitter, i.e. lateness against the absolute grid, p99 (target <= 1 ms),
   under SCHED_FIFO priority where the OS grants it (reported);
4. the trace's own figures, which `camdrum bench runtime` adds from `hmi.replay_bench`
   (it runs the bench program and the browser replay, which sit above plc): bytes per
   scan of bench_10k in steady running (target <= 100), and opening (<= 2 s) and seeking
   (<= 100 ms, the slowest of 30 random seeks) in a generated trace of 10 million scans.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from typing import Any, Callable

from plc.clock import RealClock, VirtualClock, realtime_priority
from plc.config import CPUConfig
from plc.cpu import CPU
from plc.instructions import CTU, LIMIT, NORM_X, R_TRIG, SCALE_X, TON
from plc.io import MemoryIO
from plc.program import Network, Program
from plc.tags import Tag, TagTable

NETWORKS = 29
TARGETS = {"scan_us_median": 100.0, "ladder_scan_us_median": 100.0, "traced_ratio": 3.0, "jitter_p99_ms": 1.0, "trace_bytes_per_scan": 100.0,
           "replay_open_s_10M": 2.0, "replay_seek_ms_10M": 100.0}


class SyntheticNetwork(Network):
    """About ten instructions: 4 bit operations, TON, R_TRIG, CTU, 2 word operations, 3 Real ones."""

    def __init__(self, number: int) -> None:
        self.number, self.title = number, f"synthetic {number}"
        self.ton, self.edge, self.ctu = TON(), R_TRIG(), CTU()
        n = number
        self.inp, self.mem, self.out = f"In{n % 8}", f"Mem{n}", f"Out{n}"
        self.count, self.acc, self.speed = f"Count{n}", f"Acc{n}", f"Speed{n}"

    def run(self, s) -> None:
        run = s[self.inp] and not s[self.mem]                      # A, AN
        timed = self.ton(s, IN=run or s["Clock_5Hz"], PT=30)       # O, TON
        done = self.ctu(s, CU=self.edge(s, CLK=timed), R=s["Reset"], PV=50)   # R_TRIG, CTU
        s[self.count] = self.ctu.CV                                # MOVE word
        s[self.acc] = LIMIT(0, s[self.acc] + 3, 30000)             # ADD, LIMIT word
        speed = SCALE_X(0.0, NORM_X(0, self.ctu.CV, 50), 45.0)     # NORM_X, SCALE_X Real
        s[self.speed] = speed
        s[self.mem] = done and speed > 20.0                        # CMP Real, = coil
        s[self.out] = timed


def ladder_network(number: int):
    """The same network declared as ladder rungs (`plc.ladder`), as the bench program's networks are."""
    from plc import ladder as L

    n = number
    return L.LadderNetwork(n, f"synthetic {n}", [
        L.Rung(L.Parallel((L.NO(f"In{n % 8}"), L.NC(f"Mem{n}")), L.NO("Clock_5Hz")), L.TON("T", PT=30),
               L.Coil(f"Out{n}"), L.R_TRIG("E"), L.CTU("C", R="Reset", PV=50, CV=f"Count{n}"), L.Coil("#done")),
        L.Rung(L.ADD(IN1=f"Acc{n}", IN2=3, OUT="#acc"), L.LIMIT(MN=0, IN="#acc", MX=30000, OUT=f"Acc{n}")),
        L.Rung(L.NORM_X(MIN=0, VALUE="#C.CV", MAX=50, OUT="#norm"), L.SCALE_X(MIN=0.0, VALUE="#norm", MAX=45.0,
                                                                         OUT="#speed"),
               L.MOVE(IN="#speed", OUT1=f"Speed{n}")),
        L.Rung(L.NO("#done"), L.CMP("#speed", ">", 20.0), L.Coil(f"Mem{n}")),
    ])


def synthetic_tags() -> TagTable:
    tags = [Tag(name=f"In{k}", address=f"%I0.{k}", type="Bool") for k in range(8)]
    tags += [Tag(name="Reset", address="%I1.0", type="Bool"),
             Tag(name="Clock_5Hz", address="%M0.1", type="Bool")]
    for n in range(1, NETWORKS + 1):
        tags += [Tag(name=f"Mem{n}", address=f"%M{10 + n // 8}.{n % 8}", type="Bool"),
                 Tag(name=f"Out{n}", address=f"%Q{n // 8}.{n % 8}", type="Bool"),
                 Tag(name=f"Count{n}", address=f"%MW{100 + 2 * n}", type="Int"),
                 Tag(name=f"Acc{n}", address=f"%MW{200 + 2 * n}", type="Int"),
                 Tag(name=f"Speed{n}", address=f"%MD{300 + 4 * n}", type="Real")]
    return TagTable(tags, file="<synthetic>")


def synthetic_program(ladder: bool = False) -> Program:
    make = ladder_network if ladder else SyntheticNetwork
    return Program([make(n) for n in range(1, NETWORKS + 1)])


def virtual(scans: int, trace_path: str | None = None) -> list[int]:
    return interleaved(scans, [trace_path])[0]


def interleaved(scans: int, traces: list[str | None], block: int = 250,
                ladder: list[bool] | None = None) -> list[list[int]]:
    """Scan times of one CPU per entry of `traces` (None: untraced), run in turns of `block` scans,
    so that a busy neighbour slows them all alike and their ratio stays fair. `ladder` says, per
    entry, whether its program is the ladder-declared one."""
    runs = []
    for trace, lad in zip(traces, ladder or [False] * len(traces)):
        io = MemoryIO()
        cpu = CPU(synthetic_program(lad), synthetic_tags(), io, VirtualClock(10_000_000), CPUConfig(), trace=trace)
        cpu.startup()
        runs.append((cpu, io, []))
    clock = time.perf_counter_ns
    try:
        for start in range(0, scans, block):
            for cpu, io, times in runs:
                for k in range(start, min(scans, start + block)):
                    io.inputs[0] = (k // 10) & 0xFF
                    io.inputs[1] = 1 if k % 500 == 0 else 0
                    t = clock()
                    cpu.scan()
                    times.append(clock() - t)
    finally:
        for cpu, _, _ in runs:
            cpu.close()
    return [times for _, _, times in runs]


def realtime(cycles: int, cycle_ms: int = 10) -> list[int]:
    io = MemoryIO()
    cpu = CPU(synthetic_program(), synthetic_tags(), io, RealClock(),
              CPUConfig(min_cycle_ms=cycle_ms))
    cpu.startup()
    lateness = []
    for _ in range(cycles):
        cpu.scan()
        lateness.append(cpu.last_lateness_ns)
    return lateness


def _p(values: list[int], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))]


def measure(quick: bool = False, extra: Callable[[bool], dict[str, Any]] | None = None) -> dict[str, Any]:
    """The runtime's figures, with `extra(quick)`'s (the trace's, from a layer above) merged in."""
    scans = 2000 if quick else 10000
    with tempfile.TemporaryDirectory() as tmp:
        untraced, traced, traced_jsonl, ladder, ladder_traced = interleaved(
            scans, [None, os.path.join(tmp, "bench"), os.path.join(tmp, "bench.jsonl"), None,
                    os.path.join(tmp, "ladder")], ladder=[False, False, False, True, True])
    cycles = 300 if quick else 3000
    with realtime_priority() as prioritised:
        lateness = realtime(cycles)
    median = statistics.median(untraced)
    traced_median = statistics.median(traced)
    result = {
        "scan_us_median": round(median / 1e3, 2),
        "scan_us_p99": round(_p(untraced, 0.99) / 1e3, 2),
        "scans_per_s": round(1e9 / statistics.mean(untraced)),
        "traced_scan_us_median": round(traced_median / 1e3, 2),
        "traced_ratio": round(traced_median / median, 2),
        "traced_jsonl_ratio": round(statistics.median(traced_jsonl) / median, 2),
        "ladder_scan_us_median": round(statistics.median(ladder) / 1e3, 2),
        "ladder_traced_scan_us_median": round(statistics.median(ladder_traced) / 1e3, 2),
        "jitter_p99_ms": round(_p(lateness, 0.99) / 1e6, 3),
        "jitter_max_ms": round(max(lateness) / 1e6, 3),
        "realtime_cycles": cycles,
        "realtime_cycle_ms": 10,
        "realtime_sched_fifo": prioritised,
        "virtual_scans": scans,
        "networks": NETWORKS,
        "instructions_per_network": 10,
        **(extra(quick) if extra else {}),
    }
    result["targets"] = TARGETS
    result["targets_met"] = {k: result[k] <= v for k, v in TARGETS.items() if k in result}
    return result


def main(argv: list[str], extra: Callable[[bool], dict[str, Any]] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="camdrum bench runtime", description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--quick", action="store_true", help="shorter runs (real time: 300 cycles, 3 s)")
    args = parser.parse_args(argv)
    print_figures(measure(args.quick, extra), args.json)
    return 0


def print_figures(figures: dict, as_json: bool) -> None:
    """How every `camdrum bench` prints its figures: one JSON object, or one "key  value" line each."""
    if as_json:
        print(json.dumps(figures))
        return
    width = max(map(len, figures), default=0)
    for key, value in figures.items():
        print(f"{key:<{width}}  {value}")
