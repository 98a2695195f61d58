"""Typed values from TOML tables: each key checked against a dataclass's field types.

``build_table(cls, table, where)`` builds a frozen dataclass from a parsed TOML table, refusing
unknown keys and values of the wrong type with a ``ConfigError`` naming the key;
``typed_value(type, value, key)`` checks one value (ints are taken as floats, not as bools);
``toml_value(value)`` writes one back.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any, get_args, get_origin


class ConfigError(ValueError):
    """A configuration that cannot be used; the message is one line naming the key."""


def _type_name(tp: Any) -> str:
    names = {int: "an integer", float: "a number", str: "a string", bool: "true or false"}
    return names.get(tp, getattr(tp, "__name__", str(tp)))


def typed_value(tp: Any, value: Any, key: str) -> Any:
    origin = get_origin(tp)
    if origin in (types.UnionType, typing.Union):
        inner = [a for a in get_args(tp) if a is not type(None)]
        return typed_value(inner[0], value, key)
    if origin is tuple:
        if not isinstance(value, list):
            raise ConfigError(f"{key}: expected a list of tables")
        item = get_args(tp)[0]
        return tuple(typed_value(item, v, f"{key}[{i}]") for i, v in enumerate(value))
    if origin is typing.Literal:
        if value not in get_args(tp):
            allowed = ", ".join(str(a) for a in get_args(tp))
            raise ConfigError(f"{key}: expected one of {allowed}, got {value!r}")
        return value
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{key}: expected a table")
        return build_table(tp, value, key)
    ok = isinstance(value, tp) and not (tp is not bool and isinstance(value, bool))
    if tp is float and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if not ok:
        raise ConfigError(f"{key}: expected {_type_name(tp)}, got {value!r}")
    return value


def build_table(cls: Any, table: dict[str, Any], where: str) -> Any:
    hints = typing.get_type_hints(cls)
    names = {f.name for f in dataclasses.fields(cls)}
    prefix = f"{where}." if where else ""
    for key in table:
        if key not in names:
            raise ConfigError(f"unknown key {prefix}{key}")
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in table:
            kwargs[f.name] = typed_value(hints[f.name], table[f.name], prefix + f.name)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"missing key {prefix}{f.name}")
    return cls(**kwargs)


def toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, tuple | list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    text = str(value).replace("\\", "\\\\").replace('"', '\\"')
    return f'"{text}"'
