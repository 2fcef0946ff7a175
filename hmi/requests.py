"""What a client may send, checked before anything acts on it.

Every body and websocket message is parsed here: JSON that does not parse, nests
too deep, holds an integer too large for any tag, or has a field of the wrong type
is refused with 400 or 422 and a message naming the field, never an exception from
deep inside the server.
"""
from __future__ import annotations

import json
from typing import Any, Annotated, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StrictStr, ValidationError

MAX_DEPTH = 4
"""Our messages are flat objects; anything nested deeper is refused before it is decoded."""

Name = Annotated[StrictStr, Field(min_length=1, max_length=128)]
Value = StrictBool | Annotated[StrictInt, Field(ge=-(2**63), le=2**64)] | StrictFloat | Annotated[StrictStr, Field(max_length=64)]


class BadRequest(ValueError):
    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status, self.message = status, message


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class LoginBody(_Body):
    user: Annotated[StrictStr, Field(min_length=1, max_length=64)]
    password: Annotated[StrictStr, Field(min_length=1, max_length=1024)]


class WriteBody(_Body):
    tag: Name
    value: Value


class PressBody(_Body):
    tag: Name


class AckBody(_Body):
    alarm: Name
    """An alarm id, or "all"."""


class ChooseBody(_Body):
    id: Name
    """A library program's id (`shipped:demo`, `lab:front-fork-b`)."""


class SaveBody(_Body):
    id: Name | None = None
    """The lab program this is a new version of; None: a new program (a copy)."""
    program: dict[str, Any]
    """Checked field by field by `hmi.programs.check_program`, which names what is wrong."""


class WsMessage(_Body):
    type: Literal["write", "press", "ack"]
    id: Annotated[StrictInt, Field(ge=0, le=2**53)] | Annotated[StrictStr, Field(max_length=32)] | None = None
    csrf: Annotated[StrictStr, Field(max_length=128)] | None = None
    tag: Name | None = None
    value: Value | None = None
    alarm: Name | None = None


M = TypeVar("M", bound=BaseModel)

ONE_OF = {"value": "expected true, false, a number (at most 2**64 in size) or a text of at most 64 characters",
          "id": "expected a whole number or a short text",
          "csrf": "expected the session's CSRF token as a string",
          "tag": "expected a tag name", "alarm": "expected an alarm id or \"all\""}


def _too_deep(text: str) -> bool:
    if text.count("[") + text.count("{") <= MAX_DEPTH:
        return False
    depth = 0
    in_string = escaped = False
    for c in text:
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                return True
        elif c in "]}":
            depth -= 1
    return False


def _not_json(name: str) -> None:
    raise ValueError(f"{name} is not JSON")   # Python's json reads NaN and Infinity; no browser sends them


def parse(model: type[M], text: str) -> M:
    """`text` as a `model`, or BadRequest(400: not JSON / too deep, 422: wrong fields)."""
    if _too_deep(text):
        raise BadRequest(400, f"JSON nested deeper than {MAX_DEPTH} levels")
    try:
        data = json.loads(text, parse_constant=_not_json)
    except (ValueError, RecursionError) as exc:   # ValueError: also an integer of more than 4300 digits
        raise BadRequest(400, f"not valid JSON: {str(exc)[:80]}") from None
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        if not first["loc"]:
            raise BadRequest(422, "expected a JSON object") from None
        where = str(first["loc"][0])
        # our bodies are flat: a longer location is a member of a union such as `value`
        message = ONE_OF.get(where, "wrong type") if len(first["loc"]) > 1 else first["msg"]
        raise BadRequest(422, f"field '{where}': {message}") from None
