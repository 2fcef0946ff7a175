"""Issue 23, item 5: fields invented for the emulator are never written to a real drive."""
from __future__ import annotations

import pytest

from networks.drive_map import DriveMap, EmulatorOnlyError
from rig.profile import PROFILES_DIR, Role, load_profile, parse_profile
from rig.yamlconfig import ConfigError

INVENTED = ("PRESET_1", "PRESET_7", "PRESET_SEL", "FAULT_RST")


@pytest.mark.parametrize("name", ["nfo-sinus", "nfo-sinus-hz10"])
def test_the_invented_adis_140_to_151_are_marked_emulator_only(name):
    prof = load_profile(name)
    assert sorted(f.adi for f in prof.fields if f.emulator_only) == list(range(140, 152))
    assert all(f.status == "assumed" for f in prof.fields if f.emulator_only)


def test_a_real_drive_refuses_a_profile_whose_written_fields_are_emulator_only():
    with pytest.raises(EmulatorOnlyError) as err:
        DriveMap.from_profile(load_profile("nfo-sinus"), real_drive=True)
    text = str(err.value)
    assert all(name in text for name in INVENTED) and "PRESET_SEL (ADI 147)" in text
    assert "camdrum probe" in text and "--emulated-drive" in text
    assert "ACC_TIME" not in text and "FAULT " not in text      # read or never written: not refused
    DriveMap.from_profile(load_profile("nfo-sinus"))             # the emulated drive: as before


def test_a_corrected_profile_is_accepted_on_a_real_drive():
    text = (PROFILES_DIR / "nfo-sinus.yaml").read_text().replace(", emulator_only: true", "")
    dmap = DriveMap.from_profile(parse_profile(text, "my-drive.yaml"), real_drive=True)
    assert dmap.preset_select.field.adi == 147


def test_without_invented_fields_the_speed_goes_to_the_known_setpoint_and_is_accepted():
    lines = (PROFILES_DIR / "nfo-sinus.yaml").read_text().splitlines()
    text = "\n".join(line for line in lines if "emulator_only: true" not in line or "role: fault_code" in line)
    dmap = DriveMap.from_profile(parse_profile(text, "known-only.yaml"), real_drive=True)
    assert dmap.preset_select is None and dmap.fault_reset is None
    assert {p.field.role for p in dmap.written} == {Role.mode, Role.command, Role.setpoint_hz}


def test_known_and_emulator_only_together_is_a_profile_error_with_its_line():
    text = (PROFILES_DIR / "nfo-sinus.yaml").read_text().replace(
        "min: 0, max: 7, status: assumed, emulator_only: true", "min: 0, max: 7, status: known, emulator_only: true")
    with pytest.raises(ConfigError, match=r"x\.yaml:\d+: fields\.\d+: PRESET_SEL: a `known` field cannot be"):
        parse_profile(text, "x.yaml")


def test_camdrum_run_port_refuses_before_opening_the_port(capsys):
    from job.run_cli import main

    assert main(["--port", "/dev/ttyNOPE9", "-q", "--no-trace"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("camdrum run: profile nfo-sinus: the program would write ")
    assert "serial port" not in err and "Traceback" not in err and err.count("\n") == 1
