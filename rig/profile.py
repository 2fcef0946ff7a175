"""A drive's Modbus register map as data: a YAML profile validated with pydantic.

Addresses in a profile are 0-based PDU addresses, the numbers that travel in the
frame. An S7 `Modbus_Master` reaches PDU address `a` of the holding registers with
DATA_ADDR = 40001 + a (FC3/6/16) and of the input registers with 30001 + a (FC4).

Two addressing schemes:
- `adi` (NFO Sinus, after the Anybus ADI mapping): ADI n starts at register
  base + stride*n; an access must start at an ADI's base register and cover no
  more than that ADI's words, so one request reaches exactly one ADI.
- `flat` (most drive families): each field has its own address; an access may
  span several fields but must start at a field's first register, end at a
  field's last one, and leave no hole.
Anything else gets exception 02 (illegal data address).

Each field carries a `role`, the quantity of the drive model it shows, and a
`status` (known or assumed), so that a technician can correct the map against
the real drive in YAML without touching code. A field marked `emulator_only` was
invented for the emulated drive: on a real drive its register may be another
parameter, so the program refuses to write it there (`networks.drive_map`)
until `camdrum probe` has checked it and the mark is removed.
"""
from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, model_validator

from rig.yamlconfig import ConfigError, validate_yaml

PROFILES_DIR = Path(__file__).with_name("profiles")

S7_HOLDING_BASE = 40001
"""S7 DATA_ADDR of holding register 0 (FC3/6/16)."""
S7_INPUT_BASE = 30001
"""S7 DATA_ADDR of input register 0 (FC4)."""


class Role(str, Enum):
    """What a register shows or commands in the drive model."""

    output_hz = "output_hz"            # stator (actual) frequency [Hz]
    control_hz = "control_hz"          # frequency the ramp is heading for [Hz]
    current_a = "current_a"            # motor current, rms [A]
    power_w = "power_w"                # electrical input power [W]
    power_factor = "power_factor"      # cos phi [-]
    motor_rpm = "motor_rpm"            # speed the drive commands [rpm]
    rotor_rpm = "rotor_rpm"            # estimated rotor speed [rpm]
    operating_h = "operating_h"        # time powered [h]
    running_h = "running_h"            # time running [h]
    mode = "mode"                      # local / auto / bus
    command = "command"                # run/stop command (value or control word)
    status_word = "status_word"        # status bits (bits style)
    setpoint_hz = "setpoint_hz"        # bus frequency setpoint [Hz]
    setpoint_rpm = "setpoint_rpm"      # bus speed setpoint [rpm]
    preset_select = "preset_select"    # 0 = bus setpoint, 1..7 = preset n
    accel_s = "accel_s"                # seconds per 50 Hz up
    decel_s = "decel_s"                # seconds per 50 Hz down
    fault_code = "fault_code"          # active fault, 0 = none
    fault_reset = "fault_reset"        # write 1 to reset
    preset_1 = "preset_1"
    preset_2 = "preset_2"
    preset_3 = "preset_3"
    preset_4 = "preset_4"
    preset_5 = "preset_5"
    preset_6 = "preset_6"
    preset_7 = "preset_7"


PRESET_ROLES = tuple(Role(f"preset_{n}") for n in range(1, 8))

WORDS = {"int16": 1, "uint16": 1, "int32": 2, "uint32": 2}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class RegisterField(_Strict):
    """One parameter of the drive and where it lives."""

    name: str
    role: Role
    adi: int | None = Field(default=None, ge=0)
    address: int | None = Field(default=None, ge=0, le=0xFFFF)
    type: Literal["int16", "uint16", "int32", "uint32"]
    scale: float = Field(default=1.0, gt=0)
    """Raw counts per engineering unit (Hz x10 -> 10; mA for a value in A -> 1000)."""
    unit: str = ""
    access: Literal["read", "read-write"] = "read"
    min: float | None = None
    max: float | None = None
    status: Literal["known", "assumed"]
    emulator_only: bool = False
    """Invented for the emulated drive, not from the drive's documentation: never written to a real drive."""
    description: str = ""
    _low_word_first: bool = PrivateAttr(default=False)
    """The profile's `addressing.word_order` is little (set by `Profile`)."""

    @model_validator(mode="after")
    def _emulator_only_is_assumed(self) -> RegisterField:
        if self.emulator_only and self.status == "known":
            raise ValueError(f"{self.name}: a `known` field cannot be `emulator_only` (drop one of them)")
        return self

    @property
    def words(self) -> int:
        return WORDS[self.type]

    @property
    def writable(self) -> bool:
        return self.access == "read-write"

    def encode(self, value: float) -> list[int]:
        """Engineering value -> registers in the profile's word order, saturating at the type's range."""
        bits = 16 * self.words
        signed = self.type.startswith("int")
        lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
        raw = min(max(round(value * self.scale), lo), hi) & ((1 << bits) - 1)
        words = [(raw >> (16 * (self.words - 1 - i))) & 0xFFFF for i in range(self.words)]
        return words[::-1] if self._low_word_first else words

    def decode(self, registers: list[int]) -> float:
        """Registers in the profile's word order -> engineering value."""
        raw = 0
        for r in (registers[::-1] if self._low_word_first else registers):
            raw = (raw << 16) | (r & 0xFFFF)
        bits = 16 * self.words
        if self.type.startswith("int") and raw & (1 << (bits - 1)):
            raw -= 1 << bits
        return raw / self.scale


class Addressing(_Strict):
    scheme: Literal["adi", "flat"]
    base: int = Field(default=0, ge=0, le=0xFFFF)
    """adi: PDU address of ADI 0."""
    stride: int = Field(default=4, ge=1, le=16)
    """adi: registers reserved per ADI; also the most one access may cover."""
    word_order: Literal["big", "little"] = "big"
    """32-bit values: big = high word first; little = low word first (as Anybus interfaces send them)."""
    word_order_status: Literal["known", "assumed"] = "assumed"


class ValueCommand(_Strict):
    """Run/stop as one register's value (NFO SMODE)."""

    style: Literal["value"]
    stop: int
    run_terminal: int
    """Run from the drive's own (terminal / knob) setpoint."""
    run_input: int
    """Run from the bus setpoint (or the selected preset)."""


class BitsCommand(_Strict):
    """Run/stop as bits of a control word (ABB Drives / Danfoss style)."""

    style: Literal["bits"]
    run_mask: int
    """All these bits set = run; any clear = ramp stop."""
    reset_bit: int = Field(ge=0, le=15)
    """A rising edge resets faults."""


class StatusBits(_Strict):
    ready: int = Field(ge=0, le=15)
    running: int = Field(ge=0, le=15)
    fault: int = Field(ge=0, le=15)
    remote: int = Field(ge=0, le=15)
    at_setpoint: int = Field(ge=0, le=15)


class Modes(_Strict):
    """Values of the mode register."""

    local: int
    bus: int
    auto: int | None = None


class Exceptions(_Strict):
    """Exception codes the drive answers with when it refuses a valid request."""

    not_in_bus_mode: int = Field(default=1, ge=1, le=255)
    """Run command or setpoint outside bus mode. 01: the standard's 'server in the wrong state'."""
    faulted: int = Field(default=4, ge=1, le=255)
    """Run command while a fault is active (reset first)."""
    out_of_range: int = Field(default=3, ge=1, le=255)


class FaultCodes(_Strict):
    comm_loss: int = Field(gt=0)
    comm_loss_status: Literal["known", "assumed"] = "assumed"


class Limits(_Strict):
    max_hz: float = Field(default=50.0, gt=0)
    accel_s_per_50hz: float = Field(default=5.0, gt=0)
    decel_s_per_50hz: float = Field(default=5.0, gt=0)
    presets_hz: tuple[float, float, float, float, float, float, float]
    """Factory preset frequencies; the defaults give the program's seven drum speeds."""


class Profile(_Strict):
    name: str
    description: str = ""
    addressing: Addressing
    read_functions: tuple[int, ...] = (3, 4)
    write_functions: tuple[int, ...] = (6, 16)
    modes: Modes
    command: ValueCommand | BitsCommand = Field(discriminator="style")
    status_bits: StatusBits | None = None
    exceptions: Exceptions = Exceptions()
    fault_codes: FaultCodes
    limits: Limits
    fields: tuple[RegisterField, ...]

    @model_validator(mode="after")
    def _check_map(self) -> "Profile":
        seen_roles: dict[Role, str] = {}
        occupied: dict[int, str] = {}
        for i, f in enumerate(self.fields):
            f._low_word_first = self.addressing.word_order == "little"
            where = f"fields.{i}"
            if f.role in seen_roles:
                raise ValueError(f"{where}: role {f.role.value} already given to {seen_roles[f.role]!r}")
            seen_roles[f.role] = f.name
            if self.addressing.scheme == "adi":
                if f.adi is None or f.address is not None:
                    raise ValueError(f"{where} ({f.name}): adi addressing needs `adi` and no `address`")
                if f.words > self.addressing.stride:
                    raise ValueError(f"{where} ({f.name}): {f.words} words exceed the ADI's {self.addressing.stride}")
            elif f.address is None or f.adi is not None:
                raise ValueError(f"{where} ({f.name}): flat addressing needs `address` and no `adi`")
            start = self.base_address(f)
            for a in range(start, start + f.words):
                if a > 0xFFFF:
                    raise ValueError(f"{where} ({f.name}): register {a} beyond 0xFFFF")
                if a in occupied:
                    raise ValueError(f"{where} ({f.name}): register {a} already used by {occupied[a]!r}")
                occupied[a] = f.name
        for needed in (Role.output_hz, Role.mode, Role.command, Role.setpoint_hz, Role.fault_code):
            if needed not in seen_roles:
                raise ValueError(f"fields: no field has role {needed.value}")
        if self.command.style == "bits" and self.status_bits is None:
            raise ValueError("status_bits: needed with a bits-style command")
        return self

    def base_address(self, f: RegisterField) -> int:
        """0-based PDU address of the field's first register."""
        if self.addressing.scheme == "adi":
            return self.addressing.base + self.addressing.stride * f.adi
        return f.address

    def s7_data_addr(self, f: RegisterField, function: int = 3) -> int:
        """The DATA_ADDR an S7 Modbus_Master uses for this field."""
        return (S7_INPUT_BASE if function == 4 else S7_HOLDING_BASE) + self.base_address(f)

    def field(self, role: Role) -> RegisterField | None:
        return next((f for f in self.fields if f.role == role), None)


def parse_profile(text: str, file: str = "<profile>") -> Profile:
    """Validate profile YAML; any problem is a ConfigError naming file, line and field."""
    # the command union's tags ("value"/"bits") appear in error locations but are not keys
    return validate_yaml(Profile, text, file, tags=("value", "bits"))


def load_profile(name_or_path: str | Path) -> Profile:
    """A profile by name (from rig/profiles/) or by path to a YAML file."""
    path = Path(name_or_path)
    if not path.suffix:
        path = PROFILES_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in PROFILES_DIR.glob("*.yaml")))
        raise ConfigError(f"no such profile (built in: {known})", str(path))
    return parse_profile(path.read_text(encoding="utf-8"), str(path))
