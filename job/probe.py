"""`camdrum probe`: check a drive profile against the drive on the line, at the first connection.

It reads every field of the profile once, as the profile's rules allow (one read per
field: its base register and its own words, so one ADI per read in the `adi`
scheme; FC3 if the profile allows it, else FC4), and nothing is written unless
`--write-test` asks. Per field it reports the reply (or the exception and its
meaning), the raw words, the value at the profile's scale and unit, and whether that
value is plausible for the field's type, role and min/max. It names what the drive
contradicts: exception 02 where a field should be, a preset that matches the
profile's `presets_hz` only at another scale, a 32-bit value sane only with the
other word order.

The requests go through pymodbus's client (`ModbusSerialClient`, `ModbusTcpClient`
for `tcp://host:port` gateways), not the project's own master, so that a problem in
our line layer cannot hide one in the profile. Exit: 0 all answered plausibly,
1 contradictions or implausible values, 2 usage or connection errors.
"""
from __future__ import annotations

import argparse
import inspect
import json
import logging
import re
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path

from rig.profile import PRESET_ROLES, Profile, RegisterField, Role, load_profile
from rig.yamlconfig import ConfigError

# pymodbus logs its retries and timeouts; the probe reports them in its own words.
logging.getLogger("pymodbus").addHandler(logging.NullHandler())

MEANING = {1: "illegal function", 2: "illegal data address", 3: "illegal data value", 4: "server device failure",
           5: "acknowledge", 6: "server device busy", 8: "memory parity error", 10: "gateway path unavailable",
           11: "gateway target device failed to respond"}
SCALES = (1, 10, 100, 1000)
"""Scales a preset is tried at when it does not match the profile's."""
MAX_HOURS = 200_000.0
"""Operating or running hours beyond this (23 years) are not a drive's counter."""


class ProbeError(Exception):
    """A usage or connection problem: one line for the technician, exit 2."""


@dataclass
class Endpoint:
    device: str
    baud: int = 9600
    host: str | None = None
    tcp_port: int | None = None

    def __str__(self) -> str:
        return f"tcp://{self.host}:{self.tcp_port}" if self.host else f"{self.device} at {self.baud} Bd"


def parse_port(text: str) -> Endpoint:
    """``DEVICE``, ``DEVICE@BAUD`` or ``tcp://HOST:PORT``."""
    if text.startswith("tcp://"):
        m = re.fullmatch(r"tcp://([^:/]+):(\d+)", text)
        if not m or not 0 < int(m[2]) < 65536:
            raise ProbeError(f"--port {text!r}: expected tcp://host:port")
        return Endpoint(text, host=m[1], tcp_port=int(m[2]))
    device, at, baud = text.rpartition("@")
    if not at:
        return Endpoint(text)
    if not device or not baud.isdigit() or not 300 <= int(baud) <= 115200:
        raise ProbeError(f"--port {text!r}: expected DEVICE@BAUD with a baud rate of 300..115200")
    return Endpoint(device, int(baud))


@dataclass
class FieldResult:
    name: str
    role: str
    where: str
    pdu_address: int
    function: int
    status: str
    emulator_only: bool
    reply: str = ""
    """"ok", "exception NN (meaning)" or "no reply"."""
    exception: int | None = None
    raw: list[int] = field(default_factory=list)
    value: float | None = None
    unit: str = ""
    plausible: bool | None = None
    notes: list[str] = field(default_factory=list)
    contradicts: list[str] = field(default_factory=list)
    """What the drive says against the profile (for `assumed` fields and the assumed word order)."""

    @property
    def good(self) -> bool:
        return self.reply == "ok" and bool(self.plausible) and not self.contradicts


class Master:
    """pymodbus's client with the profile's rules: reads and writes of one field at a time."""

    def __init__(self, end: Endpoint, slave_id: int, timeout_s: float, parity: str, stopbits: int) -> None:
        from pymodbus.client import ModbusSerialClient, ModbusTcpClient

        if end.host:
            self.client = ModbusTcpClient(end.host, port=end.tcp_port, timeout=timeout_s, retries=0)
        else:
            self.client = ModbusSerialClient(end.device, baudrate=end.baud, bytesize=8, parity=parity,
                                             stopbits=stopbits, timeout=timeout_s, retries=0)
        # The slave id's keyword is `device_id` in pymodbus 3.16 and was `slave` in earlier 3.x releases.
        params = inspect.signature(self.client.read_holding_registers).parameters
        self.slave_id = slave_id
        self.id_kw = {"device_id" if "device_id" in params else "slave": slave_id}
        if not self.client.connect():
            raise ProbeError(f"cannot open {end}")

    def _call(self, method: str, *args, **kw) -> tuple[str, int | None, list[int]]:
        from pymodbus.exceptions import ModbusException

        try:
            rr = getattr(self.client, method)(*args, **kw, **self.id_kw)
        except ModbusException:
            return "no reply", None, []
        if rr.isError():
            code = getattr(rr, "exception_code", None)
            if code is None:
                return "an error reply", None, []
            return f"exception {code:02d} ({MEANING.get(code, 'unknown')})", code, []
        return "ok", None, list(getattr(rr, "registers", []) or [])

    def read(self, function: int, address: int, count: int) -> tuple[str, int | None, list[int]]:
        method = "read_holding_registers" if function == 3 else "read_input_registers"
        return self._call(method, address, count=count)

    def write(self, function: int, address: int, words: list[int]) -> tuple[str, int | None]:
        if function == 6:
            reply, code, _ = self._call("write_register", address, words[0])
        else:
            reply, code, _ = self._call("write_registers", address, words)
        return reply, code

    def close(self) -> None:
        self.client.close()


def _bounds(prof: Profile, f: RegisterField) -> tuple[float, float]:
    """What a sane value of the field lies within: its min/max, inside what its role can be."""
    hz = prof.limits.max_hz
    limit = {Role.output_hz: hz, Role.control_hz: hz, Role.setpoint_hz: hz, Role.current_a: 1000.0,
             Role.power_w: 1e6, Role.power_factor: 1.0, Role.motor_rpm: 60 * hz, Role.rotor_rpm: 60 * hz,
             Role.setpoint_rpm: 60 * hz, Role.operating_h: MAX_HOURS, Role.running_h: MAX_HOURS,
             **{r: hz for r in PRESET_ROLES}}.get(f.role, float("inf"))
    lo = 0.0 if f.role in (Role.operating_h, Role.running_h) else -limit
    return (lo if f.min is None else max(lo, f.min)), (limit if f.max is None else min(limit, f.max))


def _sane(prof: Profile, f: RegisterField, value: float) -> bool:
    if f.role == Role.mode:
        return round(value) in {prof.modes.local, prof.modes.bus, prof.modes.auto}
    if f.role == Role.command and prof.command.style == "value":
        c = prof.command
        return round(value) in {c.stop, c.run_terminal, c.run_input}
    lo, hi = _bounds(prof, f)
    return lo <= value <= hi


def _where(prof: Profile, f: RegisterField, function: int) -> str:
    at = f"ADI {f.adi}" if f.adi is not None else f"addr {f.address}"
    return f"{at} = {prof.base_address(f)} ({prof.s7_data_addr(f, function)})"


def check(prof: Profile, f: RegisterField, r: FieldResult) -> None:
    """Value, plausibility and contradictions of one answered (or refused) read."""
    assumed = f.status == "assumed"
    if r.exception == 2:
        r.plausible = False
        r.contradicts.append("exception 02: the drive has no register here")
        return
    if r.reply != "ok":
        r.plausible = False
        return
    r.value = round(f.decode(r.raw), 6)
    r.unit = f.unit
    r.plausible = _sane(prof, f, r.value)
    if not r.plausible:
        r.notes.append(f"outside {_range(prof, f)}")
    if f.words == 2:
        order = prof.addressing.word_order
        other = "high word first" if order == "little" else "low word first"
        swapped = f.decode(r.raw[::-1])
        if not r.plausible and _sane(prof, f, swapped):
            r.contradicts.append(f"word order: {other} gives {swapped:g} {f.unit}, plausible "
                                 f"(the profile has word_order: {order}, {prof.addressing.word_order_status})")
        elif r.plausible and swapped != r.value and _sane(prof, f, swapped):
            r.notes.append(f"{other} would read {swapped:g} {f.unit}: compare with the drive's panel")
    if f.role in PRESET_ROLES:
        hz = prof.limits.presets_hz[PRESET_ROLES.index(f.role)]
        raw = f.decode(r.raw) * f.scale
        if abs(raw - hz * f.scale) > 1:
            other = next((s for s in SCALES if s != f.scale and abs(raw - hz * s) <= 1), None)
            if other is not None:
                r.contradicts.append(f"preset {hz:g} Hz reads {raw:g}: the drive holds it at Hz x{other:g}, "
                                     f"not the profile's scale {f.scale:g}")
            else:
                r.notes.append(f"not the profile's factory preset {hz:g} Hz (changed on the drive?)")
    if r.contradicts and not assumed:
        r.notes.append("the field is `known`: check the manual and the wiring")


def _range(prof: Profile, f: RegisterField) -> str:
    if f.role == Role.mode:
        return "the profile's modes"
    if f.role == Role.command and prof.command.style == "value":
        return "the profile's command values"
    lo, hi = _bounds(prof, f)
    return f"{lo:g}..{hi:g} {f.unit}".strip()


def probe_fields(master: Master, prof: Profile, end: Endpoint) -> list[FieldResult]:
    function = 3 if 3 in prof.read_functions else 4
    results = []
    for f in prof.fields:
        r = FieldResult(f.name, f.role.value, _where(prof, f, function), prof.base_address(f), function, f.status,
                        f.emulator_only)
        r.reply, r.exception, r.raw = master.read(function, prof.base_address(f), f.words)
        if r.reply == "no reply" and not any(x.reply != "no reply" for x in results):
            raise ProbeError(f"no reply from id {master.slave_id} on {end} to its first read "
                             f"({f.name}): check the wiring, baud rate, parity and the drive's id")
        check(prof, f, r)
        results.append(r)
    return results


def write_test(master: Master, prof: Profile, f: RegisterField, read: FieldResult) -> dict:
    """Write the field's value one count off, read it back, restore the original and read again."""
    out = {"field": f.name, "ok": False}
    if not read.good:
        out["skipped"] = "its read was not plausible or contradicted the profile, so nothing was written"
        return out
    function = 6 if f.words == 1 and 6 in prof.write_functions else 16
    address, raw = prof.base_address(f), list(read.raw)
    step = 1 if f.max is None or f.decode(raw) + 1 / f.scale <= f.max else -1
    test = f.encode(f.decode(raw) + step / f.scale)
    out.update(original=raw, written=test)

    def read_back(want: list[int]) -> str | None:
        reply, _, got = master.read(read.function, address, f.words)
        return None if reply == "ok" and got == want else reply if reply != "ok" else f"read {got} for {want}"

    reply, _ = master.write(function, address, test)
    if reply != "ok":
        out["failed"] = f"write: {reply}"
        return out
    failed = read_back(test)
    reply, _ = master.write(function, address, raw)     # restore, whatever the read back said
    if reply != "ok":
        out["failed"] = f"restore: {reply}: the field may still hold {test}"
    elif (wrong := read_back(raw)) is not None:
        out["failed"] = f"read back after the restore: {wrong}"
    elif failed is not None:
        out["failed"] = f"read back: {failed} (restored)"
    else:
        out["ok"] = True
    return out


def _cell(r: FieldResult) -> str:
    if r.value is None:
        return "-"
    return f"{r.value:g} {r.unit}".strip()


def format_table(results: list[FieldResult]) -> str:
    rows = [("field", "where: ADI = PDU (S7)", "FC", "status", "reply", "raw", "value", "verdict")]
    for r in results:
        verdict = "ok" if r.good else ("CONTRADICTS" if r.contradicts else "IMPLAUSIBLE" if r.reply == "ok" else "FAILED")
        status = r.status + (", emulator only" if r.emulator_only else "")
        rows.append((r.name, r.where, str(r.function), status, r.reply, " ".join(map(str, r.raw)) or "-", _cell(r),
                     "; ".join([verdict, *r.contradicts, *r.notes])))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]) - 1)]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(row, widths)) + "  " + row[-1] for row in rows)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="camdrum probe", description=__doc__.split("\n\n")[0])
    p.add_argument("--port", required=True, help="DEVICE, DEVICE@BAUD (default 9600, 8N1) or tcp://HOST:PORT")
    p.add_argument("--profile", default="nfo-sinus", help="drive register profile (name or YAML path)")
    p.add_argument("--id", type=int, default=1, help="the drive's Modbus id (default 1)")
    p.add_argument("--parity", choices="NEO", default="N")
    p.add_argument("--stopbits", type=int, choices=(1, 2), default=1)
    p.add_argument("--timeout", type=float, default=0.5, help="seconds to wait for each reply (default 0.5)")
    p.add_argument("--write-test", nargs="?", const="", metavar="FIELD",
                   help="write FIELD (default: the first preset) one count off, read it back and restore it")
    p.add_argument("--json", metavar="FILE", help="the report as JSON")
    return p


def _write_field(prof: Profile, name: str) -> RegisterField:
    f = next((x for x in prof.fields if x.name == name), None) if name else prof.field(Role.preset_1)
    if f is None:
        raise ProbeError(f"--write-test {name!r}: no such field in profile {prof.name}")
    if not f.writable:
        raise ProbeError(f"--write-test {f.name}: the profile has it as {f.access}; only read-write fields are written")
    if not (set(prof.write_functions) & ({6, 16} if f.words == 1 else {16})):
        raise ProbeError(f"--write-test {f.name}: the profile allows no write function for it")
    return f


def main(argv: list[str]) -> int:
    args = _parser().parse_args(argv)
    try:
        if not 1 <= args.id <= 247:
            raise ProbeError(f"--id {args.id}: a drive's id is 1..247")
        if args.timeout <= 0:
            raise ProbeError("--timeout must be positive")
        end = parse_port(args.port)
        try:
            prof = load_profile(args.profile)
        except ConfigError as exc:
            raise ProbeError(str(exc)) from None
        target = _write_field(prof, args.write_test) if args.write_test is not None else None
        master = Master(end, args.id, args.timeout, args.parity, args.stopbits)
        try:
            results = probe_fields(master, prof, end)
            written = None
            if target is not None:
                written = write_test(master, prof, target, next(r for r in results if r.name == target.name))
        finally:
            master.close()
    except ProbeError as exc:
        print(f"camdrum probe: {exc}", file=sys.stderr)
        return 2
    contradictions = [f"{r.name}: {c}" for r in results for c in r.contradicts]
    code = 0 if all(r.good for r in results) and (written is None or written["ok"]) else 1
    print(f"profile {prof.name} against id {args.id} on {end}, read-only"
          + (f" except the write test of {target.name}" if target else ""))
    print(format_table(results))
    answered = sum(r.reply == "ok" for r in results)
    print(f"\n{answered} of {len(results)} fields answered, {sum(r.good for r in results)} plausibly and uncontradicted")
    for c in contradictions:
        print(f"contradicts the profile: {c}")
    if written is not None:
        print(f"write test of {written['field']}: " + ("written, read back and restored" if written["ok"]
                                                       else written.get("failed") or written["skipped"]))
    if args.json:
        Path(args.json).write_text(json.dumps({
            "port": str(end), "profile": prof.name, "id": args.id, "exit": code,
            "fields": [asdict(r) for r in results], "contradictions": contradictions, "write_test": written,
        }, indent=2))
    return code
