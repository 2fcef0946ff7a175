"""Profiles: the register map as data, its validation and its value encoding."""
from __future__ import annotations


import pytest
from hypothesis import given, settings, strategies as st

from rig.profile import PROFILES_DIR, Role, load_profile, parse_profile
from rig.yamlconfig import ConfigError

NFO_TEXT = (PROFILES_DIR / "nfo-sinus.yaml").read_text()
PROFILES = {name: load_profile(name) for name in ("nfo-sinus", "abb-style")}


def test_nfo_registers_follow_the_adi_scheme(nfo):
    f = nfo.field(Role.output_hz)
    assert f.adi == 125 and f.status == "known"
    assert nfo.base_address(f) == 0x020C + 4 * 125
    assert nfo.s7_data_addr(f) == 40001 + 0x020C + 4 * 125
    assert nfo.s7_data_addr(f, function=4) == 30001 + 0x020C + 4 * 125


def test_nfo_presets_are_marked_assumed_and_known_adis_known(nfo):
    for n in range(1, 8):
        assert nfo.field(Role(f"preset_{n}")).status == "assumed"
    for role, adi in [(Role.current_a, 120), (Role.power_w, 121), (Role.power_factor, 122),
                      (Role.setpoint_hz, 124), (Role.mode, 34), (Role.command, 35), (Role.control_hz, 195)]:
        assert (nfo.field(role).adi, nfo.field(role).status) == (adi, "known")


def test_nfo_presets_are_hundredths_of_a_hz_and_the_tenths_variant_differs_only_there(nfo):
    """Issue 11, item 11: 0.01 Hz presets by default; the Hz x10 reading is the nfo-sinus-hz10 variant."""
    hz10 = load_profile("nfo-sinus-hz10")
    presets = [f"preset_{n}" for n in range(1, 8)]
    assert [nfo.field(Role(p)).encode(24.15) for p in presets] == [[2415]] * 7
    assert [hz10.field(Role(p)).encode(24.15) for p in presets] == [[242]] * 7  # 24.2 Hz on the drive
    assert nfo.field(Role.setpoint_hz).scale == hz10.field(Role.setpoint_hz).scale == 10  # known ADIs stay Hz x10
    assert nfo.limits.presets_hz == (16.1, 24.15, 26.83, 33.54, 46.96, 53.67, 60.38)
    assert hz10.limits.presets_hz == (16.1, 24.2, 26.8, 33.5, 47.0, 53.7, 60.4)
    unlike = {f.name for f, g in zip(nfo.fields, hz10.fields) if f != g}
    assert unlike == {f"PRESET_{n}" for n in range(1, 8)}
    same = {"name", "description", "limits", "fields"}
    assert nfo.model_dump(exclude=same) == hz10.model_dump(exclude=same)


def test_the_second_profile_is_a_different_family(nfo, abb):
    assert abb.addressing.scheme == "flat" and abb.command.style == "bits"
    assert abb.base_address(abb.field(Role.command)) == 0
    # 16384 counts = 80 Hz max there, 10 counts per Hz in the NFO map
    assert abb.field(Role.setpoint_hz).encode(80.0) == [16384]
    assert nfo.field(Role.setpoint_hz).encode(80.0) == [800]


def test_load_by_path_equals_load_by_name(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(NFO_TEXT)
    assert load_profile(p) == load_profile("nfo-sinus")


@pytest.mark.parametrize(
    "old, new, field, line_of",
    [
        ("adi: 125", "adi: 124", "fields.11", "FREQ_OUT"),             # two fields on one ADI
        ("type: uint16, status: assumed, emulator_only: true, description: \"active",
         "type: uint17, status: assumed, emulator_only: true, description: \"active",
         "fields.23.type", "name: FAULT,"),
        ("  stride: 4", "  stride: 0", "addressing.stride", "stride: 0"),
        ("  stop: 0\n", "", "command.stop", "style: value"),
        ("role: fault_code", "role: fault_kode", "fields.23.role", "name: FAULT,"),
        ("scale: 1000, unit: A", "scale: -1, unit: A", "fields.7.scale", "I_RMS"),
    ],
)
def test_errors_name_file_line_and_field(old, new, field, line_of):
    assert old in NFO_TEXT
    text = NFO_TEXT.replace(old, new, 1)
    with pytest.raises(ConfigError) as info:
        parse_profile(text, "bench.yaml")
    err = info.value
    assert err.file == "bench.yaml" and err.field == field
    lines = text.splitlines()
    expected = next(i for i, text_line in enumerate(lines, 1) if line_of in text_line)
    # a missing key is reported at its mapping; others on their own line
    assert err.line == expected or (field == "command.stop" and err.line == expected - 1)
    assert str(err).startswith(f"bench.yaml:{err.line}: {field}:")


def test_missing_role_and_unknown_profile_are_clear(tmp_path):
    text = NFO_TEXT.replace("role: fault_code,", "role: fault_reset,", 1)
    with pytest.raises(ConfigError, match="role fault_reset already given"):
        parse_profile(text, "x.yaml")
    with pytest.raises(ConfigError, match="no such profile .*nfo-sinus"):
        load_profile("no-such-drive")
    bad = tmp_path / "b.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError) as info:
        load_profile(bad)
    assert info.value.file == str(bad) and info.value.line is not None


def test_every_writable_nfo_field_has_a_range(nfo):
    for f in nfo.fields:
        if f.writable and f.role not in (Role.mode, Role.command):
            assert f.min is not None and f.max is not None, f.name


@settings(max_examples=80, deadline=None)
@given(st.sampled_from(["nfo-sinus", "abb-style"]), st.data())
def test_encode_decode_round_trip_to_the_resolution(name, data):
    prof = PROFILES[name]
    f = data.draw(st.sampled_from(prof.fields))
    bits = 16 * f.words
    lo, hi = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if f.type.startswith("int") else (0, 2 ** bits - 1)
    raw = data.draw(st.integers(lo, hi))
    value = raw / f.scale
    regs = f.encode(value)
    assert len(regs) == f.words and all(0 <= r <= 0xFFFF for r in regs)
    assert f.decode(regs) == pytest.approx(value, abs=0.5 / f.scale)
    # saturates instead of wrapping
    assert f.decode(f.encode((hi + 10) / f.scale)) == pytest.approx(hi / f.scale)


def test_word_order_little_puts_the_low_word_first_both_ways():
    text = NFO_TEXT.replace("word_order: big ", "word_order: little")
    op = next(f for f in parse_profile(text, "little.yaml").fields if f.name == "OP_TIME")
    assert op.encode(12345.67) == [0xD687, 0x0012] and op.decode([0xD687, 0x0012]) == pytest.approx(12345.67)
    big = next(f for f in load_profile("nfo-sinus").fields if f.name == "OP_TIME")
    assert big.encode(12345.67) == [0x0012, 0xD687]
