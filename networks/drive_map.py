"""What the program needs to know of the drive: the profile turned into constants.

In the LAD program these are the constants wired to DATA_ADDR and DATA_LEN and the
values written for "bus mode", "run" and "stop". Here they come from the drive
profile (rig/profiles/*.yaml), so correcting the register map in YAML
corrects the program too.

On a real drive (`camdrum run --port`) the map refuses, before anything is written,
a profile whose written fields are `emulator_only`: registers invented for the
emulated drive may be other parameters on the real one.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from rig.profile import PRESET_ROLES, Profile, Role

if TYPE_CHECKING:
    from rig.profile import RegisterField

# Write kinds (tag Write_Kind): what a loaded write is, so networks 4-5 can acknowledge it.
INIT, MANUAL, SPEED, RUN, STOP, FAULT_RESET = 1, 2, 3, 4, 5, 6
PRESET_BASE = 10
"""Write kind of preset k is PRESET_BASE + k."""


@dataclass(frozen=True)
class Param:
    """One drive parameter as Modbus_Master reaches it."""

    field: "RegisterField"
    data_addr: int
    """S7 DATA_ADDR (40001 + PDU address)."""

    @property
    def words(self) -> int:
        return self.field.words


# The nine values the receive cycle (networks 6-14) keeps fresh, in order:
# (tag, roles to try in turn).
READ_CYCLE: tuple[tuple[str, tuple[Role, ...]], ...] = (
    ("Drive_Mode", (Role.mode,)),
    ("Drive_Command", (Role.command,)),
    ("Drive_Output_Hz", (Role.output_hz,)),
    ("Drive_Setpoint_Hz", (Role.control_hz, Role.setpoint_hz)),
    ("Drive_Current_A", (Role.current_a,)),
    ("Drive_Power_W", (Role.power_w,)),
    ("Drive_Power_Factor", (Role.power_factor,)),
    ("Drive_Rotor_Rpm", (Role.rotor_rpm, Role.motor_rpm)),
    ("Drive_Operating_h", (Role.operating_h, Role.running_h)),
)


class EmulatorOnlyError(ValueError):
    """The program would write a field the profile marks `emulator_only` to a real drive."""


@dataclass(frozen=True)
class DriveMap:
    profile: Profile
    slave_id: int
    mode: Param
    command: Param
    setpoint_hz: Param
    preset_select: Param | None
    presets: tuple[Param | None, ...]
    fault_reset: Param | None
    """Where a fault is reset: its own register, or the control word's reset bit."""
    fault_reset_value: int
    reads: tuple[tuple[str, Param], ...]
    mode_bus: int
    mode_local: int
    run_value: int
    stop_value: int

    @classmethod
    def from_profile(cls, profile: Profile, slave_id: int = 1, real_drive: bool = False) -> "DriveMap":
        """The map of `profile`; with `real_drive`, EmulatorOnlyError if the program would write an emulator-only field."""
        def param(role: Role) -> Param | None:
            f = profile.field(role)
            return None if f is None else Param(f, profile.s7_data_addr(f))

        reads = []
        for tag, roles in READ_CYCLE:
            p = next((param(r) for r in roles if profile.field(r) is not None), None)
            if p is None:
                raise ValueError(f"profile {profile.name}: no field with role "
                                 f"{' or '.join(r.value for r in roles)} for {tag}")
            reads.append((tag, p))
        cmd = profile.command
        run, stop = (cmd.run_input, cmd.stop) if cmd.style == "value" else (cmd.run_mask, 0)
        fault_reset, reset_value = param(Role.fault_reset), 1
        if fault_reset is None and cmd.style == "bits":
            # A rising edge of the reset bit, with the run bits off (the drive is stopped after initialising).
            fault_reset, reset_value = param(Role.command), 1 << cmd.reset_bit
        dmap = cls(
            profile=profile, slave_id=slave_id, mode=param(Role.mode), command=param(Role.command),
            setpoint_hz=param(Role.setpoint_hz), preset_select=param(Role.preset_select),
            presets=tuple(param(r) for r in PRESET_ROLES), fault_reset=fault_reset, fault_reset_value=reset_value,
            reads=tuple(reads), mode_bus=profile.modes.bus, mode_local=profile.modes.local,
            run_value=run, stop_value=stop,
        )
        if real_drive:
            dmap.refuse_emulator_only()
        return dmap

    @property
    def written(self) -> tuple[Param, ...]:
        """Every parameter the program may write (networks 3-5 and 16)."""
        # The speed goes to the preset selector when there is one, else to the setpoint (network 16).
        speed = self.preset_select or self.setpoint_hz
        candidates = (self.mode, self.command, speed, self.fault_reset, *self.presets)
        return tuple(p for p in candidates if p is not None)

    def refuse_emulator_only(self) -> None:
        invented = [p.field for p in self.written if p.field.emulator_only]
        if invented:
            names = ", ".join(f"{f.name} ({_where(f)})" for f in invented)
            raise EmulatorOnlyError(
                f"profile {self.profile.name}: the program would write {names} to the real drive, and the "
                "profile marks them emulator_only (invented for the emulated drive; on a real drive they may be "
                "other parameters). Run `camdrum probe --port DEVICE --profile ...` against the drive, correct "
                "those fields in a copy of the profile and drop `emulator_only`; if the far end is the emulator "
                "(`camdrum drive`), add --emulated-drive")


def _where(f: RegisterField) -> str:
    return f"ADI {f.adi}" if f.adi is not None else f"address {f.address}"
