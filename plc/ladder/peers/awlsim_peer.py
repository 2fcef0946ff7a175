"""The peer program in awlsim (S7 AWL/STL): OB1 with the IEC timers SFB 4 / SFB 3 and counter SFB 0.

awlsim reads the wall clock for its timers; here its time source is a virtual
clock advanced 10 ms per cycle, so its timers see the same time as ours. The
Cython core (built when the package is built with Cython present and run with
``AWLSIM_CYTHON=2``) binds the clock in C, so with it the timers run on the wall
clock: its figure is for speed only, and the signals are compared on the pure-Python
core.
"""
from __future__ import annotations

import os
import time

from plc.ladder.peers.program import ARM, CYCLE_MS, HIGH, LOW, SIGNALS, Inputs, set_inputs

THERMOMETER = """
	L EW {word}
	L {arm}
	>=I
	S M 10.{b}
	L EW {word}
	L {low}
	<I
	= M 13.0
	L EW {word}
	L {high}
	>I
	O M 13.0
	= M 13.1
	U M 10.{b}
	U M 13.1
	S M 11.{b}
	U E 8.3
	R M 10.{b}
	R M 11.{b}
"""

def instance_dbs(sfbs: list[int]) -> str:
    """Instance DBs 1, 2, ... for the system function blocks `sfbs` (TON is SFB 4, TP SFB 3, CTU SFB 0...)."""
    return "".join(f"DATA_BLOCK DB {db}\n\tSFB {sfb}\nBEGIN\nEND_DATA_BLOCK\n" for db, sfb in enumerate(sfbs, 1))


SOURCE = instance_dbs([4, 4, 4, 3, 0, 0]) + """
ORGANIZATION_BLOCK OB 1
BEGIN
{thermometers}
	O M 11.0
	O M 11.1
	O M 11.2
	O M 11.3
	= A 0.6
	U(
	O E 8.0
	O A 0.0
	)
	UN E 8.1
	UN A 0.6
	= A 0.0
	CALL SFB 4, DB 1 (
		IN	:= A 0.0,
		PT	:= T#500ms,
		Q	:= A 0.1,
	)
	CALL SFB 4, DB 2 (
		IN	:= A 0.6,
		PT	:= T#200ms,
		Q	:= A 0.2,
	)
	UN A 0.0
	= M 14.0
	CALL SFB 4, DB 3 (
		IN	:= M 14.0,
		PT	:= T#1s,
		Q	:= A 0.3,
	)
	CALL SFB 3, DB 4 (
		IN	:= E 8.0,
		PT	:= T#300ms,
		Q	:= A 0.4,
	)
	CALL SFB 0, DB 5 (
		CU	:= E 8.2,
		R	:= E 8.3,
		PV	:= 5,
		Q	:= A 0.5,
		CV	:= AW 2,
	)
	CALL SFB 0, DB 6 (
		CU	:= A 0.0,
		R	:= E 8.3,
		PV	:= 100,
		CV	:= AW 4,
	)
END_ORGANIZATION_BLOCK
"""

OUTPUT_BITS = {"Motor": (0, 0), "UpToSpeed": (0, 1), "Horn": (0, 2), "Idle": (0, 3), "StartLamp": (0, 4),
               "BatchDone": (0, 5), "Trip": (0, 6)}


def source() -> str:
    therms = "".join(THERMOMETER.format(word=2 * n, b=n, arm=ARM, low=LOW, high=HIGH) for n in range(4))
    return SOURCE.replace("{thermometers}", therms)


class VirtualTime:
    """awlsim's time source, advanced by hand in integer ns, handed out in seconds as awlsim counts them."""

    def __init__(self) -> None:
        self.ns = 1_000_000_000_000

    def __call__(self) -> float:
        return self.ns / 1e9


def cython() -> bool:
    """Whether awlsim runs its Cython core (AWLSIM_CYTHON set, and the compiled package importable)."""
    return os.getenv("AWLSIM_CYTHON", "0") not in ("", "0")


def build():
    return build_source(source())


def build_source(awl: str):
    """An awlsim CPU loaded with `awl`, started, on a `VirtualTime` (pure-Python core) that the caller advances."""
    # Through awlsim's loader, which picks the Cython modules when AWLSIM_CYTHON asks for them
    # (the core before the compiler: awlsim's own imports need that order).
    from awlsim_loader.core import AwlSim
    from awlsim_loader.awlcompiler import AwlParser

    clock = VirtualTime()
    if not cython():
        import awlsim.core.cpu as cpu_module

        cpu_module.monotonic_time = clock
        cpu_module.S7CPU.updateTimestamp.__defaults__ = (clock,)
        # awlsim keeps time as float seconds offset towards the 31-bit ms wrap and truncates them
        # to whole ms: a virtual step of exactly 10 ms then reads as 9 or 10. Rounded, it is exact.
        cpu_module.S7CPU.now_TIME = property(lambda self: int(round(self.now * 1000.0)) & 0x7FFFFFFF)
    parser = AwlParser()
    parser.parseText(awl)
    sim = AwlSim()
    sim.load(parser.getParseTree())
    sim.startup()
    return sim, clock


def run(inputs: list[Inputs], timed: bool = False):
    sim, clock = build()
    cpu = sim.getCPU()
    image = cpu.inputs.getRawDataBytes()
    outputs = cpu.outputs.getRawDataBytes()
    flags = cpu.flags.getRawDataBytes()
    rows, times, perf = [], [], time.perf_counter_ns
    buf = bytearray(16)
    for x in inputs:
        set_inputs(buf, x)
        image[0:9] = buf[0:9]
        clock.ns += CYCLE_MS * 1_000_000
        if not cython():
            cpu.updateTimestamp()   # awlsim reads its clock every so many instructions: read it at the cycle start
        if timed:
            t = perf()
            sim.runCycle()
            times.append(perf() - t)
            continue
        sim.runCycle()
        row = []
        for s in SIGNALS:
            if s in OUTPUT_BITS:
                byte, bit = OUTPUT_BITS[s]
                row.append(bool(outputs[byte] >> bit & 1))
            elif s.startswith("Armed"):
                row.append(bool(flags[10] >> (int(s[-1]) - 1) & 1))
            elif s.startswith("Trip"):
                row.append(bool(flags[11] >> (int(s[-1]) - 1) & 1))
            else:
                off = 2 if s == "Parts" else 4
                row.append(int.from_bytes(bytes(outputs[off:off + 2]), "big", signed=True))
        rows.append(tuple(row))
    return rows, times
