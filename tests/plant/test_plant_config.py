"""Run files: SPEC §6 read as written; errors name file, line and field."""
from __future__ import annotations

import pytest

from drive_sim.plant.config import RunFileError, load_run, parse_run
from tests.plant.conftest import EXAMPLES

SPEC_EXAMPLE = """\
rig:
  type: quarter_car
  m1_kg: 15.0                      # sprung mass
  m2_kg: 2.5                       # unsprung mass
  spring: {k_N_per_m: 30000}
  damper: {c_compression_Ns_per_m: 900, c_rebound_Ns_per_m: 1800}
  tire: {model: point, k_N_per_m: 120000, c_Ns_per_m: 60, radius_m: 0.36}
drum: {speed_kmh: 12.0, radius_m: 0.5305}
cams:
  - {shape: cosine, height_m: 0.05, length_m: 0.20, s0_m: 1.20}
  - {shape: cosine, height_m: 0.03, length_m: 0.15, s0_m: 2.40}
sensor: {rate_hz: 500}
"""


def test_spec_example_is_read_as_written():
    run = parse_run(SPEC_EXAMPLE, "spec.yaml")
    assert run.rig.type == "quarter_car"
    assert (run.rig.m1_kg, run.rig.m2_kg) == (15.0, 2.5)
    assert run.rig.spring.k_N_per_m == 30000
    assert (run.rig.damper.c_compression_Ns_per_m, run.rig.damper.c_rebound_Ns_per_m) == (900, 1800)
    assert run.rig.tire.model == "point" and run.rig.tire.k_N_per_m == 120000
    assert run.rig.tire.c_Ns_per_m == 60 and run.rig.tire.radius_m == 0.36
    assert (run.drum.speed_kmh, run.drum.radius_m) == (12.0, 0.5305)
    assert [(c.height_m, c.length_m, c.s0_m) for c in run.cams] == [(0.05, 0.20, 1.20), (0.03, 0.15, 2.40)]
    assert run.sensor.rate_hz == 500
    assert run.effects.model_dump(exclude_none=True) == {}


def test_example_files_load():
    for path in sorted(EXAMPLES.glob("*.yaml")):
        assert load_run(path).rig.type in ("quarter_car", "front_fork", "swingarm")


@pytest.mark.parametrize("old,new,line,field,words", [
    ("k_N_per_m: 120000", "k_N_per_m: -5", 7, "rig.tire.k_N_per_m", "greater than 0"),
    ("c_rebound_Ns_per_m: 1800", "c_rebound: 1800", 6, "rig.damper.c_rebound_Ns_per_m", "required"),
    ("type: quarter_car", "type: quartercar", 2, "rig.type", "quarter_car"),
    ("m2_kg: 2.5", "m2_kg: heavy", 4, "rig.m2_kg", "number"),
    ("s0_m: 2.40", "s0_m: 3.30", 11, "cams.1", "circumference"),
    ("sensor: {rate_hz: 500}", "sensor: {rate_hz: 500}\nfree: [rig.tire.k_N_per_mm]", 13, "free",
     "names no parameter"),
    ("sensor: {rate_hz: 500}", "sensor: {rate_hz: 500}\neffects: {bump_stop: {k_N_per_m: 1e5}}", 13,
     "effects.bump_stop.x0_m", "required"),
])
def test_errors_name_file_line_and_field(old, new, line, field, words):
    text = SPEC_EXAMPLE.replace(old, new)
    assert text != SPEC_EXAMPLE
    with pytest.raises(RunFileError) as info:
        parse_run(text, "bad.yaml")
    err = info.value
    assert (err.file, err.line, err.field) == ("bad.yaml", line, field), str(err)
    assert words in str(err)
    assert str(err).startswith(f"bad.yaml:{line}: {field}:")


def test_yaml_syntax_error_has_a_line():
    with pytest.raises(RunFileError) as info:
        parse_run(SPEC_EXAMPLE.replace("drum: {speed_kmh", "drum: {{speed_kmh"), "syntax.yaml")
    assert info.value.line in (8, 9)  # the opening brace or where the parser gave up
    assert "syntax.yaml" in str(info.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(RunFileError) as info:
        load_run(tmp_path / "nope.yaml")
    assert "nope.yaml" in str(info.value)


def test_free_parameters_and_with_values():
    run = parse_run(SPEC_EXAMPLE + "free: [rig.tire.k_N_per_m, rig.tire.c_Ns_per_m]\n")
    assert run.free == ["rig.tire.k_N_per_m", "rig.tire.c_Ns_per_m"]
    changed = run.with_values({"rig.tire.k_N_per_m": 90000.0, "effects.bump_stop.k_N_per_m": 2e5,
                               "effects.bump_stop.x0_m": 0.02, "cams.0.height_m": 0.04})
    assert changed.get_value("rig.tire.k_N_per_m") == 90000.0
    assert changed.effects.bump_stop.x0_m == 0.02
    assert changed.cams[0].height_m == 0.04
    assert run.get_value("rig.tire.k_N_per_m") == 120000  # the original is untouched
    with pytest.raises(ValueError):
        run.with_values({"rig.tire.k_N_per_m": -1.0})
