import re

import pytest
from hypothesis import given, settings, strategies as st

from plc.errors import ConfigError
from plc.tags import Symbols, TagTable



def test_fixture_table_loads(tags):
    assert len(tags) == 12
    assert tags["Speed_Set"].access == "read-write" and tags["Speed_Set"].max == 45
    assert tags.data_blocks == {5: 16}
    mem = tags.memory()
    sym = Symbols(tags, mem)
    sym["Limit"] = -7
    assert mem.read("%DB5.DBD0", "DInt") == -7
    sym["Speed_Set"] = 25.5
    assert sym["Speed_Set"] == 25.5 and sym["%MD20"] != 0


def test_load_from_file(tmp_path, tags_yaml):
    path = tmp_path / "t.yaml"
    path.write_text(tags_yaml)
    assert "Lamp" in TagTable.load(path)


def _refused(text: str) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        TagTable.from_text(text, "bad.yaml")
    return info.value


HEAD = "tags:\n  - {name: A, address: \"%M0.0\", type: Bool}\n"


@pytest.mark.parametrize("row, field, words", [
    ('  - {name: B, address: "%MW2", type: Intt}', "type", "Input should be"),
    ('  - {name: A, address: "%M0.1", type: Bool}', "name", "duplicate"),
    ('  - {name: B, address: "%MW8191", type: Int}', "address", "outside"),
    ('  - {name: B, address: "%I1024.0", type: Bool}', "address", "outside"),
    ('  - {name: B, address: "%MB0", type: Byte}', "address", "shares storage with A"),
    ('  - {name: B, address: "%M0.0", type: Bool}', "address", "shares storage with A"),
    ('  - {name: B, address: "%MW2", type: Real}', "type", "double-word"),
    ('  - {name: B, address: "%MX2", type: Bool}', "address", "not an S7 address"),
    ('  - {name: B, address: "%MW2", type: Int, colour: red}', "colour", "unknown field"),
    ('  - {name: B, address: "%MW2", type: Int, min: 5, max: 1}', None, "above max"),
    ('  - {name: B, address: "%MW2", type: Int, access: write}', "access", "Input should be"),
    ('  - {name: B, address: "%IW2", type: Int, retain: true}', "retain", "retentive"),
    ('  - {name: B, address: "%MW2", type: Int, max: 40000}', "max", "outside the range"),
])
def test_bad_rows_name_file_line_and_field(row, field, words):
    err = _refused(HEAD + row + "\n")
    assert err.file == "bad.yaml" and err.line == 3
    assert err.field == field
    assert words in str(err) and str(err).startswith("bad.yaml:3:")


def test_overlap_reports_both_lines():
    text = HEAD + '  - {name: W, address: "%MW4", type: Word}\n  - {name: D, address: "%MD2", type: DInt}\n'
    err = _refused(text)
    assert err.line == 4 and "shares storage with W (line 3)" in str(err)


def test_neighbouring_bits_are_fine():
    table = TagTable.from_text(HEAD + '  - {name: B, address: "%M0.1", type: Bool}\n')
    assert len(table) == 2


def test_not_a_table_and_bad_yaml():
    assert _refused("- 1\n- 2\n").line == 1
    assert "not valid YAML" in str(_refused("tags: [\n"))
    assert _refused("tags:\n  - 5\n").line == 2
    err = _refused("tags: []\ntags: []\n")
    assert err.line == 2 and "twice" in str(err)


def test_unreadable_file(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        TagTable.load(tmp_path / "missing.yaml")


WIDTHS = {"X": 0, "B": 1, "W": 2, "D": 4}
TYPE_OF = {"X": "Bool", "B": "Byte", "W": "Word", "D": "DWord"}


def _spot(width, byte, bit):
    address = f"%M{byte}.{bit}" if width == "X" else f"%M{width}{byte}"
    bits = {(byte, bit)} if width == "X" else {(b, k) for b in range(byte, byte + WIDTHS[width]) for k in range(8)}
    return address, bits


@settings(max_examples=150, deadline=None)
@given(st.sampled_from("XBWD"), st.integers(0, 8), st.integers(0, 7),
       st.sampled_from("XBWD"), st.integers(0, 8), st.integers(0, 7))
def test_refused_exactly_when_storage_overlaps(w1, b1, k1, w2, b2, k2):
    a1, bits1 = _spot(w1, b1, k1)
    a2, bits2 = _spot(w2, b2, k2)
    text = (f"tags:\n  - {{name: T1, address: '{a1}', type: {TYPE_OF[w1]}}}\n"
            f"  - {{name: T2, address: '{a2}', type: {TYPE_OF[w2]}}}\n")
    if bits1 & bits2:
        err = _refused(text)
        assert err.line == 3 and re.search("shares storage with T1", str(err))
    else:
        assert len(TagTable.from_text(text)) == 2
