"""Test conditions of recordings from a sidecar YAML beside them (dyno mode for anyone's files).

A file `conditions.yaml` in the recordings' folder (or one given with `--conditions`)
maps each file name to its test conditions; an optional `columns` block renames the
files' headers into the reader's `quantity_unit` form, for files whose headers carry
no units:

    columns: {t: time_s, D: displacement_cm, F: force_N}
    files:
      run_a.csv: {setting: valve_3, gas_pressure_psi: 100}
      run_b.csv: {setting: valve_3, gas_pressure_Pa: 1.0e6, coil_current_A: 0.5}

`setting` groups files that share one damper table (a valving, a coil voltage);
`gas_pressure_*` feeds the gas-force candidate; any other number is a condition
reported beside the file and offered to the residual check as a per-file constant.
A file the sidecar does not list falls back to the conditions in its name
(`io.conditions_from_name`, the LucasDudley pattern).
"""
from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.errors import ConfigError
from plc.yamlfile import YamlDoc

SIDECAR_NAME = "conditions.yaml"
PSI = 6894.757


class ConditionsError(ConfigError):
    """A sidecar conditions file that does not validate (names file, line and field)."""

    field_format = " {}:"


class FileConditions(BaseModel):
    model_config = ConfigDict(extra="allow", frozen=True)

    setting: str | None = None
    gas_pressure_Pa: float | None = None
    gas_pressure_psi: float | None = None
    speed_m_per_s: float | None = None

    @model_validator(mode="after")
    def _numbers(self) -> FileConditions:
        for k, v in (self.model_extra or {}).items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                # pydantic turns a ValueError, not a TypeError, into a ValidationError naming the field
                raise ValueError(f"condition {k!r} must be a number (a unit in its name), got {v!r}")  # noqa: TRY004
        return self

    def as_dict(self) -> dict[str, float | str]:
        """SI conditions: the gas pressure in Pa, the setting as given, the others as they are."""
        out: dict[str, float | str] = {k: float(v) for k, v in (self.model_extra or {}).items()}
        if self.setting is not None:
            out["setting"] = self.setting
        p = self.gas_pressure_Pa if self.gas_pressure_Pa is not None else (
            self.gas_pressure_psi * PSI if self.gas_pressure_psi is not None else None)
        if p is not None:
            out["gas_pressure_Pa"] = p
        if self.speed_m_per_s is not None:
            out["speed_m_per_s"] = self.speed_m_per_s
        return out


class Sidecar(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    columns: dict[str, str] = Field(default_factory=dict)
    """Header in the file -> header the reader understands (`quantity_unit`)."""
    files: dict[str, FileConditions] = Field(default_factory=dict)


def load_sidecar(path: str | Path) -> Sidecar:
    doc = YamlDoc.load(path, ConditionsError)
    return doc.validate(Sidecar, doc.data if doc.data is not None else {})


def find_sidecar(paths: list[str | Path], given: str | Path | None = None) -> tuple[Sidecar, str | None]:
    """The sidecar given, or the one beside the first recording, or an empty one."""
    if given is not None:
        return load_sidecar(given), str(given)
    for p in paths:
        candidate = Path(p).parent / SIDECAR_NAME
        if candidate.is_file():
            return load_sidecar(candidate), str(candidate)
    return Sidecar(), None
