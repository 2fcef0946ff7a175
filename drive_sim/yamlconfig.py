"""YAML validated by a pydantic model, with errors that name file, line and field."""
from __future__ import annotations

from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

M = TypeVar("M", bound=BaseModel)


class ConfigError(ValueError):
    """A configuration file that does not validate."""

    def __init__(self, file: str, line: int | None, field: str, message: str) -> None:
        self.file, self.line, self.field, self.message = file, line, field, message
        super().__init__(f"{file}:{line if line is not None else '?'}: {field}: {message}")


def _lines(node: yaml.Node, path: tuple = (), out: dict | None = None) -> dict[tuple, int]:
    """Map each key path in a YAML node tree to its 1-based line."""
    out = {} if out is None else out
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            out[path + (k.value,)] = k.start_mark.line + 1
            _lines(v, path + (k.value,), out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _lines(v, path + (i,), out)
    return out


def _nearest_line(lines: dict[tuple, int], loc: tuple) -> int | None:
    """The line of `loc`, or of its closest enclosing key (a missing key is reported at its mapping)."""
    for n in range(len(loc), -1, -1):
        key = tuple(int(p) if isinstance(p, str) and p.isdigit() else p for p in loc[:n])
        if key in lines:
            return lines[key]
    return None


def validate_yaml(model: type[M], text: str, file: str, tags: tuple[str, ...] = ()) -> M:
    """Parse `text` and validate it as `model`; any problem is a ConfigError.

    `tags` are discriminator values pydantic puts in an error's location that are
    not keys of the file. A model-level check names the path it blames at the
    start of its message ("fields.3 (NAME): ...").
    """
    try:
        node = yaml.compose(text)
        data: Any = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise ConfigError(file, mark.line + 1 if mark else None, "<yaml>", str(exc)) from None
    if not isinstance(data, dict):
        raise ConfigError(file, 1, "<root>", f"expected a mapping of {model.__name__} fields")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = tuple(p for p in err["loc"] if p not in tags)
        msg = err["msg"].removeprefix("Value error, ")
        if not loc:
            loc = tuple(msg.split(":")[0].split(" ")[0].split("."))
        got = err.get("input")
        if err["type"] != "missing" and not isinstance(got, (dict, list)):
            msg = f"{msg} (got {got!r})"
        raise ConfigError(file, _nearest_line(_lines(node), loc), ".".join(map(str, loc)), msg) from None
