"""The panel's words for Comm_Last_Status follow the one table of STATUS words (plc.modbus_status)."""
from __future__ import annotations

import yaml

from hmi.texts import DEFAULT_PATH
from plc.modbus_status import OK, TABLE, s7_hex


def test_every_status_network_15_can_show_has_words_and_no_other_code_has():
    shown = yaml.safe_load(DEFAULT_PATH.read_text(encoding="utf-8"))["lists"]["Comm_Last_Status"]
    master = {code for code, word in TABLE.items() if word.block in ("Modbus_Master", "both")}
    assert set(shown) == master  # Network 15 copies Modbus_Master's STATUS into Comm_Last_Status
    for code, text in shown.items():
        if code != OK:
            assert text["sv"].startswith(s7_hex(code)) and text["en"].startswith(s7_hex(code)), code
