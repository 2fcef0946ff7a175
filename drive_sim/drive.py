"""The emulated variable frequency drive: modes, run/stop, ramps, presets, watchdog, faults.

The drive powers up in local mode (the manual knob). Writing the bus value to the
mode register ("Initiering" on the HMI) puts it in bus standby: bus mode, stopped.
Outside bus mode every write except to the mode register is refused with the
profile's `not_in_bus_mode` exception, which is how the real drive keeps the knob
and the bus from fighting.

Registers are reached through the profile's map (see `rig.profile` for the
access rules); a refused access raises `ModbusError` carrying the exception code
the slave sends back.
"""
from __future__ import annotations

from dataclasses import dataclass

from drive_sim import motor
from drive_sim.motor import MotorRating
from rig.profile import PRESET_ROLES, BitsCommand, RegisterField, Profile, Role

ILLEGAL_ADDRESS = 2
TRIP_CODE = 0x00FF
"""The fault code of a scripted trip (`Drive.stop_by_itself("trip")`): the emulator's own, not the manual's."""


class ModbusError(Exception):
    """A request the drive refuses; `code` is the Modbus exception code to answer with."""

    def __init__(self, code: int, reason: str) -> None:
        self.code, self.reason = code, reason
        super().__init__(f"exception {code:02d}: {reason}")


@dataclass(frozen=True)
class Access:
    """The leading `words` registers of one field, covered by a register access."""

    field: RegisterField
    words: int


def resolve(profile: Profile, address: int, count: int) -> list[Access]:
    """The fields a read/write of `count` registers at PDU `address` covers, or ModbusError(02)."""
    starts = {profile.base_address(f): f for f in profile.fields}
    if profile.addressing.scheme == "adi":
        f = starts.get(address)
        if f is None:
            raise ModbusError(ILLEGAL_ADDRESS, f"register {address:#06x} is not the base of a known ADI")
        if not 1 <= count <= f.words:
            raise ModbusError(ILLEGAL_ADDRESS, f"{f.name} has {f.words} register(s), access asked for {count}")
        return [Access(f, count)]
    out, a, end = [], address, address + count
    while a < end:
        f = starts.get(a)
        if f is None:
            raise ModbusError(ILLEGAL_ADDRESS, f"register {a} is not the start of a field")
        if a + f.words > end:
            raise ModbusError(ILLEGAL_ADDRESS, f"access ends inside {f.name}")
        out.append(Access(f, f.words))
        a += f.words
    return out


class Drive:
    """The VFD behind the Modbus slave; `advance` steps it in time, the slave reads and writes it."""

    def __init__(
        self,
        profile: Profile,
        motor_rating: MotorRating | None = None,
        *,
        watchdog_ms: int = 1000,
        initial_mode: str = "local",
        t0_ns: int = 0,
    ) -> None:
        """`watchdog_ms` = 0 disables the comm-loss watchdog; `initial_mode` is local or bus."""
        if initial_mode not in ("local", "bus"):
            raise ValueError(f"initial_mode must be 'local' or 'bus', got {initial_mode!r}")
        if watchdog_ms < 0:
            raise ValueError(f"watchdog_ms must be >= 0, got {watchdog_ms}")
        self.profile = profile
        self.motor = motor_rating or MotorRating()
        self.watchdog_ns = watchdog_ms * 1_000_000
        lim = profile.limits
        self.mode = profile.modes.bus if initial_mode == "bus" else profile.modes.local
        self.running = False
        self.from_terminal = False  # run source: knob (terminal) or bus setpoint/preset
        self.setpoint_hz = 0.0
        self.presets_hz = [self._quantise(r, hz) for r, hz in zip(PRESET_ROLES, lim.presets_hz)]
        self.preset_select = 0
        self.accel_s = lim.accel_s_per_50hz
        self.decel_s = lim.decel_s_per_50hz
        self.knob_hz = 0.0
        self.knob_run = False
        self.fault_code = 0
        self.control_word = 0
        self.output_hz = 0.0
        self.load_torque_nm = 0.0
        self.operating_ns = 0
        self.running_ns = 0
        self.t_ns = t0_ns
        self.last_request_ns = t0_ns

    # --- state -----------------------------------------------------------------

    @property
    def in_bus_mode(self) -> bool:
        return self.mode == self.profile.modes.bus

    @property
    def target_hz(self) -> float:
        """Where the ramp is heading [Hz]."""
        if self.in_bus_mode:
            if not self.running:
                return 0.0
            if self.from_terminal:
                hz = self.knob_hz
            elif self.preset_select:
                hz = self.presets_hz[self.preset_select - 1]
            else:
                hz = self.setpoint_hz
        else:
            hz = self.knob_hz if self.knob_run else 0.0
        m = self.profile.limits.max_hz
        return min(max(hz, -m), m)

    def set_knob(self, hz: float, run: bool) -> None:
        """The manual knob and run switch on the drive's front (used in local mode, and for run-from-terminal)."""
        self.knob_hz, self.knob_run = float(hz), bool(run)

    def note_request(self, now_ns: int) -> None:
        """A valid request reached this drive (feeds the comm-loss watchdog)."""
        self.last_request_ns = max(self.last_request_ns, now_ns)

    def advance(self, t_ns: int, load_torque_motor_nm: float) -> None:
        """Step to `t_ns` [ns]: watchdog, then the ramp, with the load the plant reports at the motor shaft [N·m]."""
        dt_ns = t_ns - self.t_ns
        if dt_ns < 0:
            raise ValueError(f"time went backwards: {t_ns} < {self.t_ns}")
        if (self.watchdog_ns and self.in_bus_mode and self.running
                and t_ns - self.last_request_ns > self.watchdog_ns):
            self.running = False  # controlled stop on the decel ramp
            self.fault_code = self.profile.fault_codes.comm_loss
        target, out = self.target_hz, self.output_hz
        speeding_up = abs(target) > abs(out) and target * out >= 0
        rate = 50.0 / (self.accel_s if speeding_up else self.decel_s)  # Hz/s
        step = rate * dt_ns / 1e9
        self.output_hz = target if abs(target - out) <= step else out + step * (1 if target > out else -1)
        self.load_torque_nm = float(load_torque_motor_nm)
        self.operating_ns += dt_ns
        if self.output_hz != 0.0:
            self.running_ns += dt_ns
        self.t_ns = t_ns

    def reset_fault(self) -> None:
        self.fault_code = 0

    def stop_by_itself(self, how: str) -> None:
        """Stop without the bus master's word, on the decel ramp: ``trip`` (a fault, latched as the
        watchdog's is, code `TRIP_CODE`), ``local`` (switched to local control at the front) or
        ``stop`` (a stop from elsewhere: the run command is lost)."""
        if how == "trip":
            self.running = False
            self.fault_code = TRIP_CODE
        elif how == "local":
            self._apply(Role.mode, self.profile.modes.local)
        elif how == "stop":
            self.running = False
            self.control_word = 0
        else:
            raise ValueError(f"the drive cannot stop by {how!r} (expected trip, local or stop)")

    # --- quantities by role ----------------------------------------------------

    def value(self, role: Role) -> float:
        """The engineering value a register of this role shows."""
        m, f, t = self.motor, self.output_hz, self.load_torque_nm
        p = self.profile
        match role:
            case Role.output_hz:
                return f
            case Role.control_hz:
                return self.target_hz
            case Role.current_a:
                return float(motor.current_a(t, f, m))
            case Role.power_w:
                return float(motor.electrical_power_w(t, f, m))
            case Role.power_factor:
                return float(motor.power_factor(t, f, m))
            case Role.motor_rpm:
                return 60.0 * f / m.pole_pairs
            case Role.rotor_rpm:
                return float(motor.rotor_rpm(t, f, m))
            case Role.operating_h:
                return self.operating_ns / 3.6e12
            case Role.running_h:
                return self.running_ns / 3.6e12
            case Role.mode:
                return self.mode
            case Role.command:
                if isinstance(p.command, BitsCommand):
                    return self.control_word
                if not self.running:
                    return p.command.stop
                return p.command.run_terminal if self.from_terminal else p.command.run_input
            case Role.status_word:
                return self._status_word()
            case Role.setpoint_hz:
                return self.setpoint_hz
            case Role.setpoint_rpm:
                return 60.0 * self.setpoint_hz / m.pole_pairs
            case Role.preset_select:
                return self.preset_select
            case Role.accel_s:
                return self.accel_s
            case Role.decel_s:
                return self.decel_s
            case Role.fault_code:
                return self.fault_code
            case Role.fault_reset:
                return 0
        return self.presets_hz[PRESET_ROLES.index(role)]

    def _status_word(self) -> int:
        b = self.profile.status_bits
        bits = {
            b.ready: not self.fault_code,
            b.running: self.running or self.output_hz != 0.0,
            b.fault: bool(self.fault_code),
            b.remote: self.in_bus_mode,
            b.at_setpoint: abs(self.output_hz - self.target_hz) < 0.05,
        }
        return sum(1 << bit for bit, on in bits.items() if on)

    # --- register access (called by the slave) -------------------------------

    def read_registers(self, function: int, address: int, count: int) -> list[int]:
        """Registers for an FC3/FC4 read at 0-based PDU `address`; ModbusError if refused."""
        if function not in self.profile.read_functions:
            raise ModbusError(1, f"function {function} not supported by {self.profile.name}")
        words: list[int] = []
        for acc in resolve(self.profile, address, count):
            regs = acc.field.encode(self.value(acc.field.role))
            words += regs[: acc.words]
        return words

    def write_registers(self, function: int, address: int, values: list[int]) -> None:
        """Apply an FC6/FC16 write; all fields are checked before any is changed."""
        p = self.profile
        if function not in p.write_functions:
            raise ModbusError(1, f"function {function} not supported by {p.name}")
        accesses = resolve(p, address, len(values))
        decoded: list[tuple[RegisterField, float]] = []
        i = 0
        for acc in accesses:
            f = acc.field
            if not f.writable:
                raise ModbusError(ILLEGAL_ADDRESS, f"{f.name} is read-only")
            if acc.words != f.words:
                raise ModbusError(ILLEGAL_ADDRESS, f"{f.name} must be written whole ({f.words} registers)")
            v = f.decode(values[i: i + f.words])
            i += f.words
            if (f.min is not None and v < f.min) or (f.max is not None and v > f.max):
                raise ModbusError(p.exceptions.out_of_range, f"{f.name} = {v:g} outside [{f.min}, {f.max}]")
            if f.role != Role.mode and not self.in_bus_mode:
                raise ModbusError(p.exceptions.not_in_bus_mode, f"{f.name}: drive not in bus mode")
            self._check(f, v)
            decoded.append((f, v))
        for f, v in decoded:
            self._apply(f.role, v)

    def _check(self, f: RegisterField, v: float) -> None:
        p = self.profile
        if f.role == Role.mode and int(v) not in {x for x in (p.modes.local, p.modes.bus, p.modes.auto) if x is not None}:
            raise ModbusError(p.exceptions.out_of_range, f"{f.name}: no mode {int(v)}")
        if f.role == Role.command:
            if isinstance(p.command, BitsCommand):
                run = int(v) & p.command.run_mask == p.command.run_mask
            else:
                c = p.command
                if int(v) not in (c.stop, c.run_terminal, c.run_input):
                    raise ModbusError(p.exceptions.out_of_range, f"{f.name}: no command {int(v):#x}")
                run = int(v) != c.stop
            if run and self.fault_code and not self._resets(int(v)):
                raise ModbusError(p.exceptions.faulted, f"fault {self.fault_code:#x} active: reset first")

    def _resets(self, cw: int) -> bool:
        """A control word with a rising edge on the reset bit (bits-style command only)."""
        c = self.profile.command
        return isinstance(c, BitsCommand) and bool(cw >> c.reset_bit & 1) and not self.control_word >> c.reset_bit & 1

    def _apply(self, role: Role, v: float) -> None:
        p = self.profile
        match role:
            case Role.mode:
                if int(v) != self.mode:
                    self.running = False  # a change of control place drops the run command: bus standby
                self.mode = int(v)
            case Role.command:
                if isinstance(p.command, BitsCommand):
                    if self._resets(int(v)):
                        self.reset_fault()
                    self.control_word = int(v)
                    self.running = int(v) & p.command.run_mask == p.command.run_mask and not self.fault_code
                    self.from_terminal = False
                else:
                    self.running = int(v) != p.command.stop
                    self.from_terminal = int(v) == p.command.run_terminal
            case Role.setpoint_hz:
                self.setpoint_hz = v
            case Role.setpoint_rpm:
                self.setpoint_hz = v * self.motor.pole_pairs / 60.0
            case Role.preset_select:
                self.preset_select = int(v)
            case Role.accel_s:
                self.accel_s = v
            case Role.decel_s:
                self.decel_s = v
            case Role.fault_reset:
                if int(v) == 1:
                    self.reset_fault()
            case _ if role in PRESET_ROLES:
                self.presets_hz[PRESET_ROLES.index(role)] = v

    def _quantise(self, role: Role, hz: float) -> float:
        """A value as its register would hold it (the profile's resolution)."""
        f = self.profile.field(role)
        return f.decode(f.encode(hz)) if f else hz
