"""Fault injection on the slave's replies, configurable and counted.

At most one fault per reply. A queued fault (`inject`) is used first, which is how
tests get a fault exactly where they want it; otherwise one is drawn from the
configured probabilities with a seeded generator, so a training session can be
replayed. `exception_reply` replaces the answer before the request is executed
(the drive refused it); every other fault hits the reply on its way out, after
the request took effect, as a reply lost or damaged on the wire would.
"""
from __future__ import annotations

import random
from collections import Counter, deque
from enum import Enum

from pydantic import BaseModel, ConfigDict, Field, model_validator

from plc.modbus_pdu import encode_exception
from plc.rtu_line import with_crc


class FaultKind(str, Enum):
    no_reply = "no_reply"
    late_reply = "late_reply"
    crc_error = "crc_error"
    garbled_byte = "garbled_byte"
    exception_reply = "exception_reply"
    wrong_id = "wrong_id"


class FaultConfig(BaseModel):
    """Probability of each fault per reply, and how the faults look."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    no_reply: float = Field(default=0.0, ge=0, le=1)
    late_reply: float = Field(default=0.0, ge=0, le=1)
    crc_error: float = Field(default=0.0, ge=0, le=1)
    garbled_byte: float = Field(default=0.0, ge=0, le=1)
    exception_reply: float = Field(default=0.0, ge=0, le=1)
    wrong_id: float = Field(default=0.0, ge=0, le=1)
    late_ms: float = Field(default=1500.0, ge=0)
    """Extra delay of a late reply [ms]; beyond a master's timeout it becomes a stray reply."""
    exception_code: int = Field(default=6, ge=1, le=255)
    """Code of an injected exception reply (06 = slave device busy)."""
    seed: int = 0

    @model_validator(mode="after")
    def _total(self) -> "FaultConfig":
        if sum(getattr(self, k.value) for k in FaultKind) > 1:
            raise ValueError("fault probabilities add up to more than 1")
        return self


class Faults:
    """Chooses and applies the faults; `counts` says how many of each were injected."""

    def __init__(self, config: FaultConfig | None = None) -> None:
        self.config = config or FaultConfig()
        self._rng = random.Random(self.config.seed)
        self._queue: deque[FaultKind] = deque()
        self.counts: Counter[str] = Counter()

    def inject(self, kind: FaultKind | str, times: int = 1) -> None:
        """Queue `kind` for the next `times` replies."""
        self._queue.extend([FaultKind(kind)] * times)

    def draw(self) -> FaultKind | None:
        """The fault for the next reply, or None."""
        if self._queue:
            return self._queue.popleft()
        r, acc = self._rng.random(), 0.0
        for kind in FaultKind:
            acc += getattr(self.config, kind.value)
            if r < acc:
                return kind
        return None

    def exception_pdu(self, function: int) -> bytes:
        self.counts[FaultKind.exception_reply.value] += 1
        return encode_exception(function, self.config.exception_code)

    def damage(self, kind: FaultKind, frame: bytes) -> tuple[bytes | None, int]:
        """Apply a wire-side fault to a finished reply: (frame or None, extra delay [ns])."""
        self.counts[kind.value] += 1
        match kind:
            case FaultKind.no_reply:
                return None, 0
            case FaultKind.late_reply:
                return frame, round(self.config.late_ms * 1e6)
            case FaultKind.crc_error:
                return frame[:-2] + bytes([frame[-2] ^ 0xFF, frame[-1]]), 0
            case FaultKind.garbled_byte:
                i = self._rng.randrange(1, len(frame) - 2)  # a data byte; CRC left as sent
                return frame[:i] + bytes([frame[i] ^ (1 << self._rng.randrange(8))]) + frame[i + 1:], 0
            case FaultKind.wrong_id:
                return with_crc(bytes([frame[0] % 247 + 1]) + frame[1:-2]), 0
        raise ValueError(f"{kind} is not a wire-side fault")
