"""awlsim as an independent S7 oracle: our instructions and a few networks against the same logic in AWL.

`InstructionOracle` runs the IEC timers and counters (SFB 0-5) and the edge
instructions FP / FN in awlsim beside `plc.instructions`' TON, TOF, TP, CTU, CTD,
CTUD and the P / N contacts, on one sequence of inputs and cycle times, and lists
every scan where an output differs. `NetworkOracle` does the same for a network
declared in `plc.ladder` and its hand translation to AWL. The differences and
their reasons are in docs/runtime.md (ladder, the peers).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from plc.ladder.peers.awlsim_peer import cython, instance_dbs

INSTRUCTIONS_AWL = instance_dbs([4, 5, 3, 0, 1, 2]) + """
ORGANIZATION_BLOCK OB 1
BEGIN
	CALL SFB 4, DB 1 (IN := E 0.0, PT := MD 100, Q := A 0.0, ET := MD 10)
	CALL SFB 5, DB 2 (IN := E 0.1, PT := MD 104, Q := A 0.1, ET := MD 14)
	CALL SFB 3, DB 3 (IN := E 0.2, PT := MD 108, Q := A 0.2, ET := MD 18)
	CALL SFB 0, DB 4 (CU := E 0.3, R := E 0.4, PV := MW 112, Q := A 0.3, CV := MW 22)
	CALL SFB 1, DB 5 (CD := E 0.5, LOAD := E 0.6, PV := MW 112, Q := A 0.4, CV := MW 24)
	CALL SFB 2, DB 6 (CU := E 0.7, CD := E 1.0, R := E 1.1, LOAD := E 1.2, PV := MW 112, QU := A 0.5, QD := A 0.6, CV := MW 26)
	U E 1.3
	FP M 30.0
	= A 1.0
	U E 1.4
	FN M 30.1
	= A 1.1
END_ORGANIZATION_BLOCK
"""

INPUTS = ("TON.IN", "TOF.IN", "TP.IN", "CTU.CU", "CTU.R", "CTD.CD", "CTD.LD", "CTUD.CU",
          "CTUD.CD", "CTUD.R", "CTUD.LD", "P.CLK", "N.CLK")
OUTPUTS = ("TON.Q", "TON.ET", "TOF.Q", "TOF.ET", "TP.Q", "TP.ET", "CTU.Q", "CTU.CV", "CTD.Q", "CTD.CV",
           "CTUD.QU", "CTUD.QD", "CTUD.CV", "P.Q", "N.Q")


class Awlsim:
    """An awlsim CPU on a virtual clock: `cycle(dt_ms)` advances the clock and runs OB1 once."""

    def __init__(self, source: str) -> None:
        if cython():
            raise RuntimeError("the oracle needs awlsim's pure-Python core (its clock can be set); unset AWLSIM_CYTHON")
        from plc.ladder.peers.awlsim_peer import build_source

        self.sim, self.clock = build_source(source)
        self.cpu = self.sim.getCPU()
        self.inputs = self.cpu.inputs.getRawDataBytes()
        self.outputs = self.cpu.outputs.getRawDataBytes()
        self.flags = self.cpu.flags.getRawDataBytes()

    def cycle(self, dt_ms: int) -> None:
        self.clock.ns += dt_ms * 1_000_000
        self.cpu.updateTimestamp()
        self.sim.runCycle()

    def bit(self, area: bytearray, byte: int, bit: int) -> bool:
        return bool(area[byte] >> bit & 1)

    def word(self, area: bytearray, byte: int) -> int:
        return int.from_bytes(bytes(area[byte:byte + 2]), "big", signed=True)

    def dword(self, area: bytearray, byte: int) -> int:
        return int.from_bytes(bytes(area[byte:byte + 4]), "big", signed=True)

    def set_dword(self, area: bytearray, byte: int, value: int) -> None:
        area[byte:byte + 4] = value.to_bytes(4, "big", signed=True)

    def set_word(self, area: bytearray, byte: int, value: int) -> None:
        area[byte:byte + 2] = value.to_bytes(2, "big", signed=True)


class _Time:
    """The part of a scan context the instructions read: the cycle's start time, and P/N's memory bits."""

    def __init__(self) -> None:
        self.now_ns = 0
        self.mem: dict[str, bool] = {}

    def __getitem__(self, name: str) -> bool:
        return self.mem.get(name, False)

    def __setitem__(self, name: str, value: bool) -> None:
        self.mem[name] = value


@dataclass
class Difference:
    step: int
    output: str
    ours: Any
    awlsim: Any
    inputs: dict = field(default_factory=dict)


class InstructionOracle:
    """Our instruction library and awlsim's SFBs / FP / FN, fed the same inputs and cycle times."""

    def __init__(self, pt_ms: tuple[int, int, int], pv: int) -> None:
        from plc.instructions import CTD, CTU, CTUD, TOF, TON, TP

        self.pt, self.pv = pt_ms, pv
        self.awl = Awlsim(INSTRUCTIONS_AWL)
        for off, pt in zip((100, 104, 108), pt_ms):
            self.awl.set_dword(self.awl.flags, off, pt)
        self.awl.set_word(self.awl.flags, 112, pv)
        self.ton, self.tof, self.tp = TON(), TOF(), TP()
        self.ctu, self.ctd, self.ctud = CTU(), CTD(), CTUD()
        self.s = _Time()
        self.t_ms = 0
        self.differences: list[Difference] = []
        self.reasons: list[str | None] = []
        """Per step: the known reason our TP may part from awlsim's there, or None."""
        self.steps = 0

    def step(self, dt_ms: int, x: dict[str, bool]) -> None:
        from plc.instructions import N, P

        a, s = self.awl, self.s
        before = (self.tp._running, self.tp._start, self.tp._in)
        for i, name in enumerate(INPUTS):
            byte, bit = divmod(i, 8)
            mask = 1 << bit
            a.inputs[byte] = a.inputs[byte] | mask if x[name] else a.inputs[byte] & ~mask & 0xFF
        a.cycle(dt_ms)
        self.t_ms += dt_ms
        s.now_ns = self.t_ms * 1_000_000
        ton_pt, tof_pt, tp_pt = self.pt
        self.ton(s, IN=x["TON.IN"], PT=ton_pt)
        self.tof(s, IN=x["TOF.IN"], PT=tof_pt)
        self.tp(s, IN=x["TP.IN"], PT=tp_pt)
        self.ctu(s, CU=x["CTU.CU"], R=x["CTU.R"], PV=self.pv)
        self.ctd(s, CD=x["CTD.CD"], LD=x["CTD.LD"], PV=self.pv)
        self.ctud(s, CU=x["CTUD.CU"], CD=x["CTUD.CD"], R=x["CTUD.R"], LD=x["CTUD.LD"], PV=self.pv)
        ours = {"TON.Q": self.ton.Q, "TON.ET": self.ton.ET, "TOF.Q": self.tof.Q, "TOF.ET": self.tof.ET,
                "TP.Q": self.tp.Q, "TP.ET": self.tp.ET, "CTU.Q": self.ctu.Q, "CTU.CV": self.ctu.CV,
                "CTD.Q": self.ctd.Q, "CTD.CV": self.ctd.CV, "CTUD.QU": self.ctud.QU, "CTUD.QD": self.ctud.QD,
                "CTUD.CV": self.ctud.CV, "P.Q": P(s, x["P.CLK"], "P_M"), "N.Q": N(s, x["N.CLK"], "N_M")}
        theirs = {"TON.Q": a.bit(a.outputs, 0, 0), "TON.ET": a.dword(a.flags, 10),
                  "TOF.Q": a.bit(a.outputs, 0, 1), "TOF.ET": a.dword(a.flags, 14),
                  "TP.Q": a.bit(a.outputs, 0, 2), "TP.ET": a.dword(a.flags, 18),
                  "CTU.Q": a.bit(a.outputs, 0, 3), "CTU.CV": a.word(a.flags, 22),
                  "CTD.Q": a.bit(a.outputs, 0, 4), "CTD.CV": a.word(a.flags, 24),
                  "CTUD.QU": a.bit(a.outputs, 0, 5), "CTUD.QD": a.bit(a.outputs, 0, 6),
                  "CTUD.CV": a.word(a.flags, 26), "P.Q": a.bit(a.outputs, 1, 0), "N.Q": a.bit(a.outputs, 1, 1)}
        self.reasons.append(tp_reason(self, before, x))
        for name in OUTPUTS:
            if ours[name] != theirs[name]:
                self.differences.append(Difference(self.steps, name, ours[name], theirs[name], dict(x)))
        self.steps += 1


def tp_reason(oracle: "InstructionOracle", before: tuple, x: dict) -> str | None:
    """Why our TP and awlsim's SFB 3 part at this step, if it is one of the two known reasons
    (docs/runtime.md): `before` is our TP's (running, start, IN) before the step."""
    running, start, was_in = before
    now, pt = oracle.s.now_ns, oracle.pt[2] * 1_000_000
    ended = running and now - start >= pt
    if ended and x["TP.IN"] and not was_in:
        return "a rising edge of IN in the very scan the pulse ends starts a new pulse (awlsim ignores it)"
    if ended and not x["TP.IN"]:
        return "in the scan the pulse ends with IN FALSE, ET shows PT for that scan (awlsim resets it to 0 at once)"
    return None


AWL_AREA = {"I": "E", "Q": "A", "M": "M"}


def awl_operand(tags, name: str) -> str:
    """A tag's address as AWL (German mnemonics, as awlsim reads them): %M51.1 -> M 51.1, %IW96 -> EW 96."""
    a = tags[name].location
    area = AWL_AREA[a.area]
    if a.bit is not None:
        return f"{area} {a.byte}.{a.bit}"
    return f"{area}{a.width} {a.byte}"


class NetworkOracle:
    """A `plc.ladder` network on our CPU and its AWL translation on awlsim, on the same inputs each scan.

    `awl` is OB1's body with ``{Tag}`` placeholders for the tags' addresses and M 900.x as scratch.
    """

    def __init__(self, network, awl: str, tags, inputs: list[str], outputs: list[str]) -> None:
        from plc.clock import VirtualClock
        from plc.cpu import CPU
        from plc.io import MemoryIO
        from plc.program import Program

        self.tags, self.inputs, self.outputs = tags, inputs, outputs
        body = awl.format(**{t.name: awl_operand(tags, t.name) for t in tags if t.location.area in AWL_AREA})
        self.awl = Awlsim(f"ORGANIZATION_BLOCK OB 1\nBEGIN\n{body}\nEND_ORGANIZATION_BLOCK\n")
        self.io = MemoryIO()
        self.cpu = CPU(Program([network]), tags, self.io, VirtualClock(10_000_000))
        self.cpu.startup()
        self.differences: list[Difference] = []
        self.steps = 0

    def _area(self, area: str) -> bytearray:
        return {"I": self.awl.inputs, "Q": self.awl.outputs, "M": self.awl.flags}[area]

    def _awl_value(self, name: str):
        t = self.tags[name]
        a = t.location
        buf = self._area(a.area)
        if a.bit is not None:
            return bool(buf[a.byte] >> a.bit & 1)
        n = {"B": 1, "W": 2, "D": 4}[a.width]
        return int.from_bytes(bytes(buf[a.byte:a.byte + n]), "big", signed=t.type in ("Int", "DInt"))

    def _put(self, buf: bytearray, name: str, value) -> None:
        t = self.tags[name]
        a = t.location
        if a.bit is not None:
            buf[a.byte] = buf[a.byte] | (1 << a.bit) if value else buf[a.byte] & ~(1 << a.bit) & 0xFF
        else:
            n = {"B": 1, "W": 2, "D": 4}[a.width]
            buf[a.byte:a.byte + n] = int(value).to_bytes(n, "big", signed=t.type in ("Int", "DInt"))

    def step(self, values: dict) -> None:
        for name, value in values.items():
            self._put(self._area(self.tags[name].location.area), name, value)
            if self.tags[name].location.area == "I":
                self._put(self.io.inputs, name, value)       # our CPU reads it at its input-image read
            else:
                self.cpu.modify(name, value)
        self.awl.cycle(10)
        self.cpu.scan()
        for name in self.outputs:
            ours, theirs = self.cpu.read(name), self._awl_value(name)
            if ours != theirs:
                self.differences.append(Difference(self.steps, name, ours, theirs, dict(values)))
        self.steps += 1
