"""The drive's YAML files, read by `plc.yamlfile`: errors read ``file:line: field: message``."""
from __future__ import annotations

from typing import TypeVar

from pydantic import BaseModel

from plc import errors
from plc.yamlfile import YamlDoc

M = TypeVar("M", bound=BaseModel)


class ConfigError(errors.ConfigError):
    """A drive configuration file (profile, faults) that does not validate."""

    field_format = " {}:"


def validate_yaml(model: type[M], text: str, file: str, tags: tuple[str, ...] = ()) -> M:
    """Parse `text` and validate it as `model`; any problem is a ConfigError (see `YamlDoc.validate`)."""
    doc = YamlDoc(text, file, ConfigError)
    return doc.validate(model, doc.data, tags=tags)
