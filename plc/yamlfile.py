"""Reading YAML at the edge: values plus the line each came from.

Pydantic validates the values; when it refuses one, `validate` turns its
location into the file's line, so a `ConfigError` says ``hmi_tags.yaml:42:
field 'type': ...`` instead of a stack of pydantic internals.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

from plc.errors import ConfigError

Loc = tuple[Any, ...]
M = TypeVar("M", bound=pydantic.BaseModel)


class YamlDoc:
    """A parsed YAML document: `data` and the 1-based line of every key and item."""

    def __init__(self, text: str, file: str) -> None:
        self.file = file
        self.lines: dict[Loc, int] = {}
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            self.data = loader.construct_document(node) if node is not None else None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise ConfigError(f"not valid YAML: {getattr(exc, 'problem', exc)}", file,
                              mark.line + 1 if mark else None) from None
        finally:
            loader.dispose()
        if node is not None:
            self._walk(node, ())

    @classmethod
    def load(cls, path: str | Path) -> "YamlDoc":
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"cannot read: {exc.strerror}", str(path)) from None
        return cls(text, str(path))

    def _walk(self, node: yaml.Node, loc: Loc) -> None:
        self.lines.setdefault(loc, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, value_node in node.value:
                key = key_node.value
                if key in seen:
                    raise ConfigError("key given twice in one mapping", self.file,
                                      key_node.start_mark.line + 1, str(key))
                seen.add(key)
                self.lines[loc + (key,)] = key_node.start_mark.line + 1
                self._walk(value_node, loc + (key,))
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                self._walk(item, loc + (i,))

    def line(self, loc: Loc) -> int | None:
        """The line of `loc`, or of its nearest enclosing key or item."""
        while loc not in self.lines and loc:
            loc = loc[:-1]
        return self.lines.get(loc)

    def error(self, loc: Loc, message: str, field: str | None = None) -> ConfigError:
        return ConfigError(message, self.file, self.line(loc), field)

    def validate(self, model: type[M], value: Any, loc: Loc = ()) -> M:
        """`model.model_validate(value)`, refusals reported with file, line and field."""
        try:
            return model.model_validate(value)
        except pydantic.ValidationError as exc:
            first = exc.errors()[0]
            where = loc + tuple(first["loc"])
            field = ".".join(str(p) for p in first["loc"]) or None
            raise self.error(where, _plain(first), field) from None


def _plain(error: dict[str, Any]) -> str:
    msg = error["msg"]
    if error["type"] == "extra_forbidden":
        return "unknown field"
    return msg.removeprefix("Value error, ")
