"""Server-side value checks: access, type range and the tag's limits."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, settings, strategies as st

from hmi.entry import EntryRefused, parse_entry


def test_read_only_tag_is_refused(tags):
    with pytest.raises(EntryRefused, match="read-only"):
        parse_entry(tags["Speed_Kmh"], 12.0)


def test_limits_and_message(tags):
    assert parse_entry(tags["Cooling_Limit"], "40,5") == 40.5   # Swedish decimal comma
    with pytest.raises(EntryRefused, match="above the upper limit 120"):
        parse_entry(tags["Cooling_Limit"], 121)
    with pytest.raises(EntryRefused, match="below the lower limit"):
        parse_entry(tags["Count_Limit"], 0)


@pytest.mark.parametrize("raw", ["abc", "", "nan", "inf", None, [1], True])
def test_not_a_number_is_refused(tags, raw):
    with pytest.raises(EntryRefused):
        parse_entry(tags["Cooling_Limit"], raw)


def test_integer_tag_needs_whole_number(tags):
    assert parse_entry(tags["Count_Limit"], "5000") == 5000
    with pytest.raises(EntryRefused, match="whole number"):
        parse_entry(tags["Count_Limit"], 12.5)


def test_bool(tags):
    assert parse_entry(tags["Temp_1_Active"], "true") is True
    assert parse_entry(tags["Temp_1_Active"], False) is False
    with pytest.raises(EntryRefused):
        parse_entry(tags["Temp_1_Active"], "maybe")


@settings(max_examples=60, deadline=None)
@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6))
def test_accepted_exactly_within_limits(tags, x):
    tag = tags["Cooling_Limit"]
    inside = tag.min <= x <= tag.max
    try:
        value = parse_entry(tag, x)
    except EntryRefused:
        assert not inside
    else:
        assert inside and math.isclose(value, x)


@settings(max_examples=60, deadline=None)
@given(st.integers(min_value=-(2**40), max_value=2**40))
def test_dint_entries_within_limits(tags, n):
    tag = tags["Count_Limit"]
    try:
        assert parse_entry(tag, str(n)) == n
        assert tag.min <= n <= tag.max
    except EntryRefused:
        assert not tag.min <= n <= tag.max
