"""Errors of the runtime.

`ConfigError` is raised at the edge, while a file is read: it names the file,
the line and the field, so that the message alone tells the user what to fix.
The others are raised while the CPU runs.
"""
from __future__ import annotations


class PLCError(Exception):
    """Base of every error the runtime raises on purpose."""


class ConfigError(PLCError, ValueError):
    """A configuration file (tag table, CPU settings, run file, ...) is wrong.

    Reads ``file:line: field 'x': message``. The packages built on the runtime
    subclass it only to keep the wording their users know (`field_format`).
    """

    field_format = " field {!r}:"

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 field: str | None = None) -> None:
        self.message = message
        self.file = file
        self.line = line
        self.field = field
        where = ":".join(str(p) for p in (file, line) if p is not None)
        what = self.field_format.format(field) if field else ""
        super().__init__(f"{where}:{what} {message}" if where else f"{what.strip()} {message}".lstrip())


class AddressError(PLCError, ValueError):
    """An S7 address is malformed, outside its area, or does not fit its type."""


class RangeError(PLCError, ValueError):
    """A value does not fit the data type it is written as (or the tag's limits)."""


class AccessError(PLCError, PermissionError):
    """A write to a tag the HMI may only read, or a force outside I/Q."""


class ProgramError(PLCError, RuntimeError):
    """A network raised; the CPU went to STOP. `network` is its number."""

    def __init__(self, message: str, network: int | str | None = None) -> None:
        self.network = network
        super().__init__(message)


class ReplayError(PLCError):
    """A trace cannot be replayed (malformed, or made by another program)."""
