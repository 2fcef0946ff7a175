"""Tag conditions such as ``Motor_Run == false`` or ``TC1_C > 80``: replay breakpoints and alarms."""
from __future__ import annotations

import operator
import re
from dataclasses import dataclass
from typing import Any

OPS = {"==": operator.eq, "!=": operator.ne, "<": operator.lt, "<=": operator.le,
       ">": operator.gt, ">=": operator.ge}


@dataclass(frozen=True)
class Condition:
    tag: str
    op: str
    value: bool | float

    @classmethod
    def parse(cls, text: str) -> "Condition":
        m = re.fullmatch(r"\s*([A-Za-z_%][\w.%]*)\s*(==|!=|<=|>=|<|>)\s*(\S+)\s*", text)
        if not m:
            raise ValueError(f"condition {text!r}: expected 'Tag OP value' with OP one of "
                             f"==, !=, <, <=, >, >= and value true, false or a number")
        raw = m.group(3)
        if raw.lower() in ("true", "false"):
            return cls(m.group(1), m.group(2), raw.lower() == "true")
        try:
            return cls(m.group(1), m.group(2), float(raw.replace(",", ".")))
        except ValueError:
            raise ValueError(f"condition {text!r}: {raw!r} is not true, false or a number") from None

    def holds(self, v: Any) -> bool:
        """True when the tag's value `v` meets the condition; an unknown value never does."""
        if not isinstance(v, (bool, int, float)):
            return False
        return bool(OPS[self.op](v, self.value))

    def __str__(self) -> str:
        v = str(self.value).lower() if isinstance(self.value, bool) else f"{self.value:g}"
        return f"{self.tag} {self.op} {v}"
