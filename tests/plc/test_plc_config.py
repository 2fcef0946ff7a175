import pytest

from plc.config import CPUConfig
from plc.errors import ConfigError


def test_cpu_config_loads_from_yaml(tmp_path):
    path = tmp_path / "cpu.yaml"
    path.write_text("max_cycle_ms: 200\nmin_cycle_ms: 10\nsafe_outputs:\n  '%Q0.2': true\n")
    cfg = CPUConfig.load(path)
    assert (cfg.max_cycle_ms, cfg.min_cycle_ms, cfg.safe_outputs) == (200, 10, {"%Q0.2": True})
    assert CPUConfig().max_cycle_ms == 150 and CPUConfig().system_memory_byte == 1


@pytest.mark.parametrize("text, line, field", [
    ("min_cycle_ms: 0\nmax_cycle_ms: 7000\n", 2, "max_cycle_ms"),
    ("max_cycle_ms: 100\nmin_cycle_ms: 200\n", 1, None),
    ("max_cycle_ms: 100\ncycle: 5\n", 2, "cycle"),
    ("system_memory_byte: 3\nclock_memory_byte: 3\n", 1, None),
])
def test_bad_cpu_config_names_file_line_and_field(tmp_path, text, line, field):
    path = tmp_path / "cpu.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as info:
        CPUConfig.load(path)
    assert (info.value.file, info.value.line, info.value.field) == (str(path), line, field)
    assert str(info.value).startswith(f"{path}:{line}:")
