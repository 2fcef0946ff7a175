"""A toy bench on the real tag table, for the panel's browser tests: quick and fully controlled.

`panel_link()` gives a `MemoryLink` over `networks/hmi_tags.yaml` holding the demo
program's step table and the drive's presets, and a small logic in the spirit of
networks 16, 17, 22 and 26: initialise, program control, start (refused while a
temperature stop stands), stop, reset, and the drive's output and run bit following the program.
"""
from __future__ import annotations

from hmi.plc_link import MemoryLink
from networks.program import tags_path
from networks.program_file import PRESET_SPEEDS_KMH, load_program, preset_number, supply_hz_for
from plc.tags import TagTable

KMH_PER_DRUM_HZ = 12.0


def initial_values(program) -> dict:
    v = {"Steps_In_Program": len(program.steps), "Cycles_In_Program": program.cycles,
         "Count_Limit": program.count_limit, "Cooling_Limit": 40.0, "Stop_Reason": 0, "Drive_Mode": 1}
    for n in range(1, 5):
        v |= {f"TC{n}_C": 21.5 + n / 2, f"TC{n}_Lower": 10.0, f"TC{n}_Upper": 80.0}
    for k, kmh in enumerate(PRESET_SPEEDS_KMH, start=1):
        hz = round(supply_hz_for(kmh), 1)
        v |= {f"Preset{k}_Hz": hz, f"Preset{k}_Hz_New": hz, f"Preset{k}_kmh": hz / 16.1 * KMH_PER_DRUM_HZ}
    for i, step in enumerate(program.steps, start=1):
        v |= {f"Step{i}_Preset": preset_number(step.speed_kmh), f"Step{i}_Rotations": step.rotations}
    return v


def logic(v: dict, ramp_kmh_per_scan: float | None = None) -> None:
    if v["Init_Button"]:
        v["Drive_Bus_Standby"], v["Drive_Mode"] = True, 3
    if v["Program_Button"]:
        v["Program_Mode"], v["Manual_Mode"] = True, False
    if v["Start_Button"] and v["Program_Mode"] and not v["Program_Active"]:
        blocked = v["Stop_Temperature"] or v["Comm_Fault"]
        v["Start_Refused"] = bool(blocked)
        if not blocked:
            v["Program_Active"], v["Step_Number"], v["Cycle_Number"] = True, max(1, v["Step_Number"]), 1
    if v["Stop_Button"] and v["Program_Active"]:
        v["Program_Active"], v["Stop_Reason"], v["Stop_Count"] = False, 3, v["Stop_Count"] + 1
    if v["Reset_Button"]:
        v["Rotations_Since_Reset"] = 0
    preset = v[f"Step{v['Step_Number']}_Preset"] if v["Step_Number"] else 0
    wanted = v[f"Preset{preset}_kmh"] if preset else 0.0
    v["Active_Preset"] = preset
    v["Speed_Wanted_kmh"], v["Drum_Hz_Wanted"] = wanted, wanted / KMH_PER_DRUM_HZ
    target = wanted if v["Program_Active"] else 0.0
    if ramp_kmh_per_scan is None:
        v["Speed_Actual_kmh"] = target
    else:      # the drive's ramp: stopping takes a while, and the drum turns meanwhile
        now = v["Speed_Actual_kmh"]
        v["Speed_Actual_kmh"] = now + max(-ramp_kmh_per_scan, min(ramp_kmh_per_scan, target - now))
    v["Drive_Output_Hz"] = v["Speed_Actual_kmh"] / KMH_PER_DRUM_HZ * 16.1
    v["Drive_Command"] = 0x101 if v["Program_Active"] else 0       # the run bit the drive reads back
    left = max(0, v["Count_Limit"] - v["Rotations_Since_Reset"])
    v["Time_Remaining_s"] = left / v["Drum_Hz_Wanted"] if v["Drum_Hz_Wanted"] else 0.0


def panel_link(program: str = "demo", cycle_s: float = 0.01, ramp_kmh_per_scan: float | None = None) -> MemoryLink:
    """`ramp_kmh_per_scan`: the drum's speed follows the wanted one at this rate (None: at once)."""
    test_program = load_program(program)
    tags = TagTable.load(tags_path())
    return MemoryLink(list(tags), values=initial_values(test_program), logic=lambda v: logic(v, ramp_kmh_per_scan),
                      cycle_s=cycle_s, program=test_program)
