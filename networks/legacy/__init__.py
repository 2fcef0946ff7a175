"""The networks as they were before issue 15: one Python module per network.

Kept, unchanged but for their imports, as the reference the ladder networks are
proven against (`tests/program/test_program_ladder_equivalence.py`): the same
test programs and random action sequences must give the same trace from both.
Remove this package, and that test, once nobody needs the comparison any more.
"""
from __future__ import annotations

from plc.modbus import Port
from plc.program import Network, Program


def build_legacy_program(drive, port: Port, test_program) -> Program:
    """`networks.program.build_program` with the Python modules instead of the ladder networks."""
    from networks.legacy.n01_comm_load import CommLoad
    from networks.legacy.n02_modbus_master import ModbusMaster
    from networks.legacy.n03_05_send_logic import SendWrite, WriteDone, WriteFailed
    from networks.legacy.n06_14_receive_cycle import receive_cycle
    from networks.legacy.n15_comm_supervision import CommSupervision
    from networks.legacy.n16_write_commands import WriteCommands
    from networks.legacy.n17_stop_request import StopRequest
    from networks.legacy.n18_rotation_count import RotationCount
    from networks.legacy.n19_cyclic_step_count import CyclicStepCount
    from networks.legacy.n20_restart_rule import RestartRule
    from networks.legacy.n21_count_limit import CountLimit
    from networks.legacy.n22_run_pulse import RunPulse
    from networks.legacy.n23_speed_calc import SpeedCalc
    from networks.legacy.n24_time_remaining import TimeRemaining
    from networks.legacy.n25_read_thermocouples import ReadThermocouples
    from networks.legacy.n26_temperature_interlock import TemperatureInterlock
    from networks.legacy.n27_thermocouple_faults import ThermocoupleFaults
    from networks.legacy.n28_cooling_control import CoolingControl
    from networks.legacy.n29_cooling_relays import CoolingRelays
    from networks.program import startup_block

    networks: list[Network] = [
        CommLoad(port), ModbusMaster(port, drive.slave_id), SendWrite(), WriteDone(drive), WriteFailed(),
        *receive_cycle(drive), CommSupervision(), WriteCommands(drive), StopRequest(), RotationCount(),
        CyclicStepCount(), RestartRule(), CountLimit(), RunPulse(), SpeedCalc(), TimeRemaining(),
        ReadThermocouples(), TemperatureInterlock(), ThermocoupleFaults(), CoolingControl(), CoolingRelays(),
    ]
    return Program(networks, startup=startup_block(test_program, drive))
