"""Reading YAML at the edge: values plus the line each came from.

Pydantic validates the values; when it refuses one, `validate` turns its
location into the file's line, so a `ConfigError` says ``hmi_tags.yaml:42:
field 'type': ...`` instead of a stack of pydantic internals. Every YAML file
of the project is read here; a package that words its errors its own way
passes its `ConfigError` subclass as `error`.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml

from plc.errors import ConfigError

Loc = tuple[Any, ...]
M = TypeVar("M", bound=pydantic.BaseModel)


class YamlDoc:
    """A parsed YAML document: `data` and the 1-based line of every key and item."""

    def __init__(self, text: str, file: str, error: type[ConfigError] = ConfigError) -> None:
        self.file = file
        self.error_type = error
        self.lines: dict[Loc, int] = {}
        loader = yaml.SafeLoader(text)
        try:
            node = loader.get_single_node()
            self.data = loader.construct_document(node) if node is not None else None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise error(f"not valid YAML: {getattr(exc, 'problem', exc)}", file,
                        mark.line + 1 if mark else None) from None
        finally:
            loader.dispose()
        if node is not None:
            self._walk(node, ())

    @classmethod
    def load(cls, path: str | Path, error: type[ConfigError] = ConfigError) -> "YamlDoc":
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise error(f"cannot read: {exc.strerror}", str(path)) from None
        return cls(text, str(path), error)

    def _walk(self, node: yaml.Node, loc: Loc) -> None:
        self.lines.setdefault(loc, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            seen: set[Any] = set()
            for key_node, value_node in node.value:
                key = key_node.value
                if key in seen:
                    raise self.error_type("key given twice in one mapping", self.file,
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
        return self.error_type(message, self.file, self.line(loc), field)

    def validate(self, model: type[M], value: Any, loc: Loc = (), tags: tuple[str, ...] = ()) -> M:
        """`model.model_validate(value)`, refusals reported with file, line and field.

        `tags` are the union selectors (discriminator values, member class names)
        pydantic puts in an error's location although they are no keys of the file.
        A model-level check of `model` blames a field by starting its message with
        that field's path: ``"cams.1: ends beyond the drum"``, ``"fields.3 (NAME): ..."``.
        """
        try:
            return model.model_validate(value)
        except pydantic.ValidationError as exc:
            first = exc.errors()[0]
            where = tuple(p for p in first["loc"] if p not in tags)
            message = _plain(first)
            named = None if where else _NAMED.match(message)
            if first["type"] in ("union_tag_invalid", "union_tag_not_found"):
                where += (first["ctx"]["discriminator"].strip("'"),)
            elif named and named["path"].split(".")[0] in model.model_fields:
                where = tuple(int(p) if p.isdigit() else p for p in named["path"].split("."))
                message = f"{named['name']}: {named['rest']}" if named["name"] else named["rest"]
            field = ".".join(str(p) for p in where) or None
            raise self.error(loc + where, message, field) from None


_NAMED = re.compile(r"(?P<path>\w+(?:\.\w+)*)(?: \((?P<name>[^)]*)\))?: (?P<rest>.*)", re.S)
"""A model-level message that names the path it blames: ``path: ...`` or ``path (NAME): ...``."""


def _plain(error: dict[str, Any]) -> str:
    """Pydantic's message without its prefixes, with the refused value when it is a plain one."""
    if error["type"] == "extra_forbidden":
        msg = "unknown field"
    elif error["type"] == "model_type":
        msg = f"expected a mapping of {error['ctx']['class_name']} fields"
    else:
        msg = error["msg"].removeprefix("Value error, ")
    got = error.get("input")
    if error["type"] != "missing" and "input" in error and not isinstance(got, (dict, list)):
        msg += f" (got {got!r})"
    return msg
