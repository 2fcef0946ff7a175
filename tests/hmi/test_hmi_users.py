"""Users file, sessions and the login limiter."""
from __future__ import annotations

import pytest

from hmi.hmi_config import load_hmi_config
from hmi.sessions import NS_PER_S, LoginLimiter, SessionTable
from hmi.users import Role, UserStore, add_user
from plc.errors import ConfigError


class FakeClock:
    def __init__(self):
        self.t = 0

    def __call__(self) -> int:
        return self.t


def test_users_file_holds_hashes_never_passwords(tmp_path):
    path = tmp_path / "users.yaml"
    add_user(path, "olle", Role.operator, "s3cret-password")
    add_user(path, "lisa", Role.viewer, "another-password")
    text = path.read_text()
    assert "s3cret-password" not in text and "another-password" not in text
    assert oct(path.stat().st_mode & 0o777) == "0o600"
    store = UserStore.load(path)
    assert store.verify("olle", "s3cret-password") is Role.operator
    assert store.verify("lisa", "another-password") is Role.viewer
    assert store.verify("olle", "another-password") is None
    assert store.verify("nobody", "s3cret-password") is None
    # the same password gets a different salt and hash for another user
    add_user(path, "kalle", Role.viewer, "s3cret-password")
    import yaml
    users = yaml.safe_load(path.read_text())["users"]
    assert users["kalle"]["scrypt"] != users["olle"]["scrypt"]


def test_add_user_refuses_weak_input(tmp_path):
    with pytest.raises(ValueError, match="at least 8"):
        add_user(tmp_path / "u.yaml", "olle", Role.operator, "short")
    with pytest.raises(ValueError, match="user name"):
        add_user(tmp_path / "u.yaml", "ol le", Role.operator, "long-enough-pw")


def test_bad_users_file_names_file_line_field(tmp_path):
    path = tmp_path / "users.yaml"
    path.write_text("users:\n  olle:\n    role: admin\n    salt: 00\n    scrypt: 00\n")
    with pytest.raises(ConfigError) as err:
        UserStore.load(path)
    assert err.value.file == str(path) and err.value.line == 3 and "role" in err.value.field


def test_hmi_config_names_a_missing_tag(tmp_path, tags):
    path = tmp_path / "hmi.yaml"
    path.write_text("alarms:\n  - {id: x, when: Comm_Fault == true, text: a}\n"
                    "  - {id: y, when: No_Such_Tag == true, text: b}\n"
                    "trends: {speed: Speed_Kmh, temperatures: [Temp_1]}\n")
    with pytest.raises(ConfigError) as err:
        load_hmi_config(path, set(tags.tags))
    assert err.value.line == 3 and "No_Such_Tag" in str(err.value)
    path.write_text("alarms:\n  - {id: x, when: Comm_Fault is on, text: a}\ntrends: {speed: S, temperatures: [T]}\n")
    with pytest.raises(ConfigError) as err:
        load_hmi_config(path, set(tags.tags))
    assert err.value.line == 2 and "when" in err.value.field


def test_sessions_idle_out_and_close():
    clock = FakeClock()
    table = SessionTable(clock, idle_timeout_ns=60 * NS_PER_S)
    s = table.open("olle", Role.operator)
    assert len(s.token) >= 40 and s.csrf != s.token
    clock.t = 59 * NS_PER_S
    assert table.get(s.token) is s
    clock.t += 61 * NS_PER_S
    assert table.get(s.token) is None
    s2 = table.open("olle", Role.operator)
    table.close(s2.token)
    assert table.get(s2.token) is None and table.get(None) is None


def test_login_limiter_window():
    clock = FakeClock()
    lim = LoginLimiter(clock, max_failures=3, window_ns=10 * NS_PER_S)
    for _ in range(3):
        assert lim.retry_after_s("10.0.0.1", "olle") == 0
        lim.failed("10.0.0.1", "olle")
    assert lim.retry_after_s("10.0.0.1", "olle") == 11
    assert lim.retry_after_s("10.0.0.2", "olle") > 0       # per user name too
    assert lim.retry_after_s("10.0.0.1", "lisa") > 0       # and per address
    assert lim.retry_after_s("10.0.0.2", "lisa") == 0
    clock.t = 11 * NS_PER_S
    assert lim.retry_after_s("10.0.0.1", "olle") == 0


def test_shipped_hmi_config_fits_the_program_tag_table():
    from hmi.hmi_config import DEFAULT_PATH
    from networks.program import tags_path
    from plc.tags import TagTable

    table = TagTable.load(tags_path())
    cfg = load_hmi_config(DEFAULT_PATH, set(table.tags))
    assert {a.id for a in cfg.alarms} >= {"comm_fault", "temperature_stop", "count_limit", "drive_fault"}
    assert all(table[b].type == "Bool" and table[b].access == "read-write" for b in cfg.buttons)
    assert len(cfg.trends.temperatures) == 4
