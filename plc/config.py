"""CPU settings (the device configuration of TIA Portal that matters here), from YAML.

    max_cycle_ms: 150          # cycle monitoring, 1..6000 ms
    min_cycle_ms: 10           # 0 = free-running; else the cycle is padded to this
    system_memory_byte: 1      # %MB1: FirstScan, DiagStatusUpdate, AlwaysTRUE, AlwaysFALSE; null = off
    clock_memory_byte: 0       # %MB0: 10, 5, 2.5, 2, 1.25, 1, 0.625, 0.5 Hz; null = off
    safe_outputs:              # output values in STOP (default all 0)
      "%Q0.2": true
"""
from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.yamlfile import YamlDoc


class CPUConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    max_cycle_ms: int = Field(150, ge=1, le=6000)
    min_cycle_ms: int = Field(0, ge=0, le=6000)
    system_memory_byte: int | None = Field(1, ge=0, lt=8192)
    clock_memory_byte: int | None = Field(0, ge=0, lt=8192)
    safe_outputs: dict[str, bool | int | float] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> "CPUConfig":
        if self.min_cycle_ms > self.max_cycle_ms:
            raise ValueError(f"min_cycle_ms {self.min_cycle_ms} is above max_cycle_ms {self.max_cycle_ms}")
        if self.system_memory_byte is not None and self.system_memory_byte == self.clock_memory_byte:
            raise ValueError("system and clock memory cannot share one byte")
        return self

    @classmethod
    def load(cls, path: str | Path) -> "CPUConfig":
        doc = YamlDoc.load(path)
        return doc.validate(cls, doc.data or {})
