"""The Cam Drum program: networks 1-30 in order, and the start-up block that loads a test program.

`build_program(drive, port, test_program)` builds the `Program` the CPU runs: the
thesis's 29 networks and the inferred drive supervision (30) are ladder rungs (`plc.ladder`); the start-up block stays Python, a
loop over the step table as an SCL block would be.
The drive's register map (`DriveMap`, from the profile) supplies the constants
the networks send; the port carries the Modbus traffic (a `plc.modbus.Port` on
any link, or on none for a replay).
"""
from __future__ import annotations

from importlib import resources

from plc.modbus import Port
from plc.modbus_status import status_of_exception
from plc.program import Network, Program

from networks.drive_map import DriveMap
from networks.n01_comm_load import CommLoad
from networks.n02_modbus_master import ModbusMaster
from networks.n03_05_send_logic import SendWrite, WriteDone, WriteFailed
from networks.n06_14_receive_cycle import receive_cycle
from networks.n15_comm_supervision import CommSupervision
from networks.n16_write_commands import WriteCommands
from networks.n17_stop_request import StopRequest
from networks.n18_rotation_count import RotationCount
from networks.n19_cyclic_step_count import CyclicStepCount
from networks.n20_restart_rule import RestartRule
from networks.n21_count_limit import CountLimit
from networks.n22_run_pulse import RunPulse
from networks.n23_speed_calc import SpeedCalc
from networks.n24_time_remaining import TimeRemaining
from networks.n25_read_thermocouples import ReadThermocouples
from networks.n26_temperature_interlock import TemperatureInterlock
from networks.n27_thermocouple_faults import ThermocoupleFaults
from networks.n28_cooling_control import CoolingControl
from networks.n29_cooling_relays import CoolingRelays
from networks.n30_drive_supervision import DriveSupervision
from networks.program_file import TestProgram, step_table


def tags_path():
    """The program's tag table, shipped with the package (networks/hmi_tags.yaml)."""
    return resources.files("networks") / "hmi_tags.yaml"


class Settings(Network):
    """Start-up defaults of the technician's settings (temperature, cooling)."""

    def __init__(self, tc_lower_c: float = 10.0, tc_upper_c: float = 80.0,
                 cooling_limit_c: float = 40.0) -> None:
        self.tc_lower_c, self.tc_upper_c, self.cooling_limit_c = tc_lower_c, tc_upper_c, cooling_limit_c

    number = 100
    title = "Start-up: settings"

    def run(self, s) -> None:
        for n in range(1, 5):
            s[f"TC{n}_Lower"] = self.tc_lower_c
            s[f"TC{n}_Upper"] = self.tc_upper_c
        s["Cooling_Limit"] = self.cooling_limit_c


class LoadTestProgram(Network):
    """Start-up: the test program into the step table (DB2), its count limit, and the drive's presets."""

    number = 101
    title = "Start-up: load the test program"

    def __init__(self, program: TestProgram, drive: DriveMap) -> None:
        self.program, self.drive = program, drive

    def run(self, s) -> None:
        for tag, value in step_table(self.program).items():
            s[tag] = value
        for k, (param, hz) in enumerate(zip(self.drive.presets, self.drive.profile.limits.presets_hz), start=1):
            # What the drive holds: its factory preset at the register's resolution.
            stored = param.field.decode(param.field.encode(hz)) if param is not None else hz
            s[f"Preset{k}_Hz"] = stored
            s[f"Preset{k}_Hz_New"] = stored


def startup_block(test_program: TestProgram, drive: DriveMap) -> list[Network]:
    """OB100: the settings' defaults, then the test program into DB2 (a loop over a table: SCL, not LAD)."""
    return [Settings(), LoadTestProgram(test_program, drive)]


def build_program(drive: DriveMap, port: Port, test_program: TestProgram) -> Program:
    networks: list[Network] = [
        CommLoad(port),
        ModbusMaster(port, drive.slave_id),
        SendWrite(), WriteDone(drive), WriteFailed(status_of_exception(drive.profile.exceptions.not_in_bus_mode)),
        *receive_cycle(drive),
        CommSupervision(),
        WriteCommands(drive),
        StopRequest(),
        RotationCount(),
        CyclicStepCount(),
        RestartRule(),
        CountLimit(),
        RunPulse(),
        SpeedCalc(),
        TimeRemaining(),
        ReadThermocouples(),
        TemperatureInterlock(),
        ThermocoupleFaults(),
        CoolingControl(),
        CoolingRelays(),
        DriveSupervision(drive),
    ]
    assert [n.number for n in networks] == list(range(1, 31))
    return Program(networks, startup=startup_block(test_program, drive))


def program_factory(program: str | TestProgram = "demo", profile: str = "nfo-sinus"):
    """A builder of the program with no link behind its port, for `plc.replay.replay` (the trace supplies the replies)."""
    from rig.profile import load_profile
    from networks.program_file import load_program

    test_program = program if isinstance(program, TestProgram) else load_program(program)
    drive = DriveMap.from_profile(load_profile(profile))
    return lambda: build_program(drive, Port(), test_program)
