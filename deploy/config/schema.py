# SPDX-License-Identifier: Apache-2.0
"""Strict conversion of parsed YAML into frozen dataclasses, with errors that name the field.

``build(cls, data, file)`` walks the dataclass's type hints: ``int``, ``float``, ``str``,
``bool``, ``Literal[...]``, ``tuple[float, float]`` (fixed length), ``tuple[X, ...]`` (a list),
``X | None`` and nested dataclasses. Unknown keys, missing required keys and wrong types raise
:class:`~coloco.errors.ConfigError` with a dotted path such as ``agents[1].start``. After a
dataclass is built, its optional ``validate(file, path)`` method checks cross-field rules.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin, get_type_hints

from coloco.errors import ConfigError
from coloco.yaml_files import read_yaml

T = TypeVar("T")


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Parse a YAML file into a mapping; a missing, unreadable, malformed or non-mapping file is a ConfigError."""
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(str(path), "", f"expected a mapping at the top level, got {_kind(data)}")
    return data


def build(cls: type[T], data: Any, file: str, path: str = "") -> T:
    """Build dataclass ``cls`` from ``data`` or raise ConfigError naming ``file`` and the field."""
    if not isinstance(data, dict):
        raise ConfigError(file, path, f"expected a mapping, got {_kind(data)}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise ConfigError(file, _join(path, str(key)), f"unknown key (known: {known})")
    values: dict[str, Any] = {}
    for name, f in fields.items():
        sub = _join(path, name)
        if name in data:
            values[name] = _convert(hints[name], data[name], file, sub)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(file, sub, "required key is missing")
    obj = cls(**values)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(file, path)
    return obj


def _convert(hint: Any, value: Any, file: str, path: str) -> Any:
    origin = get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        options = get_args(hint)
        if value is None and type(None) in options:
            return None
        (inner,) = [o for o in options if o is not type(None)]
        return _convert(inner, value, file, path)
    if origin is Literal:
        allowed = get_args(hint)
        if value not in allowed or isinstance(value, bool) != any(isinstance(a, bool) for a in allowed):
            raise ConfigError(file, path, f"expected one of {', '.join(map(repr, allowed))}, got {value!r}")
        return value
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, list):
            raise ConfigError(file, path, f"expected a list, got {_kind(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, file, f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(file, path, f"expected a list of {len(args)} values, got {len(value)}")
        return tuple(_convert(a, v, file, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value, strict=True)))
    if dataclasses.is_dataclass(hint):
        return build(hint, value, file, path)  # type: ignore[arg-type]
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(file, path, f"expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(file, path, f"expected an integer, got {value!r}")
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(file, path, f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(file, path, f"expected a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(file, path, f"expected a string, got {_kind(value)}")
        return value
    raise TypeError(f"unsupported type {hint!r} at {path}")  # a programming error


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def _kind(value: Any) -> str:
    if value is None:
        return "nothing"
    names = {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean"}
    return names.get(type(value), type(value).__name__)


def require(condition: bool, file: str, path: str, reason: str) -> None:
    """Raise ConfigError(file, path, reason) unless ``condition``."""
    if not condition:
        raise ConfigError(file, path, reason)
