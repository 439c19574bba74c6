"""A small validator that turns TOML tables into frozen dataclasses.

Each config dataclass declares its fields with `spec(...)`: a docstring with the SI unit and
an optional range check. `parse(cls, table, path)` rejects unknown keys, checks types and
ranges, and raises ConfigError naming the dotted field path, so a user sees exactly which
line of the scenario to fix.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from typing import Any, Callable

from .errors import ConfigError

Check = Callable[[Any], "str | None"]


def spec(doc: str, default: Any = dataclasses.MISSING, check: Check | None = None, choices=None):
    """A dataclass field carrying its documentation (with units) and validation."""
    meta = {"doc": doc, "check": check, "choices": choices}
    if isinstance(default, (list, dict)):
        return dataclasses.field(default_factory=lambda: default, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def positive(x) -> str | None:
    return None if x > 0 else f"must be > 0, got {x!r}"


def non_negative(x) -> str | None:
    return None if x >= 0 else f"must be >= 0, got {x!r}"


def in_range(lo: float, hi: float, hi_open: bool = True) -> Check:
    def check(x):
        ok = lo <= x < hi if hi_open else lo <= x <= hi
        return None if ok else f"must be in [{lo}, {hi}{')' if hi_open else ']'}, got {x!r}"

    return check


def all_positive(xs) -> str | None:
    return None if all(x > 0 for x in xs) else f"every entry must be > 0, got {list(xs)!r}"


def nonzero_vector(xs) -> str | None:
    return None if any(x != 0 for x in xs) else "must be a non-zero vector"


def _optional_inner(tp):
    """X for `X | None`."""
    return [a for a in typing.get_args(tp) if a is not type(None)][0]


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return f"an array of {_type_name(args[0])}s"
        return f"an array of {len(args)} {_type_name(args[0])}s"
    if origin is dict:
        return "a table"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(tp, getattr(tp, "__name__", str(tp)))


def _convert(value: Any, tp, path: str):
    """Convert one TOML value to the declared Python type, or raise ConfigError."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        return _convert(value, _optional_inner(tp), path)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(path, f"must be a table, got {value!r}")
        return parse(tp, value, path)
    if origin is dict:
        _, vtp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(path, f"must be a table of tables, got {value!r}")
        return {k: _convert(v, vtp, f"{path}.{k}") for k, v in value.items()}
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            if not isinstance(value, (list, tuple)):
                raise ConfigError(path, f"must be an array, got {value!r}")
            args = (args[0],) * len(value)
        if not isinstance(value, (list, tuple)) or len(value) != len(args):
            raise ConfigError(path, f"must be {_type_name(tp)}, got {value!r}")
        return tuple(_convert(v, a, f"{path}[{i}]") for i, (v, a) in enumerate(zip(value, args)))
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(path, f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(path, f"must be finite, got {value!r}")
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(path, f"must be an integer, got {value!r}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, f"must be true or false, got {value!r}")
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(path, f"must be a string, got {value!r}")
        return value
    raise TypeError(f"unsupported config type {tp} at {path}")


def parse(cls, table: dict, path: str = ""):
    """Build dataclass `cls` from a TOML table, validating every field."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    prefix = f"{path}." if path else ""
    unknown = sorted(set(table) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(prefix + unknown[0], f"unknown key (known keys here: {known})")
    values = {}
    for name, f in fields.items():
        fpath = prefix + name
        if name not in table:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(fpath, f"is required ({f.metadata.get('doc', '')})")
            continue
        value = _convert(table[name], hints[name], fpath)
        choices = f.metadata.get("choices")
        if choices is not None and value not in choices:
            raise ConfigError(fpath, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        check = f.metadata.get("check")
        if check is not None and value is not None:
            problem = check(value)
            if problem:
                raise ConfigError(fpath, f"{problem} ({f.metadata['doc']})")
        values[name] = value
    obj = cls(**values)
    validate = getattr(obj, "validate", None)
    if validate is not None:
        validate(path)
    return obj


def default_text(f: dataclasses.Field) -> str:
    """A field's default as TOML would write it; "required" where there is none."""
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        value = f.default_factory()  # type: ignore[misc]
    else:
        return "required"
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(format(v, "g") if isinstance(v, float) else str(v) for v in value) + "]"
    if isinstance(value, float):
        return format(value, "g")
    return str(value) if not dataclasses.is_dataclass(value) else ""


def leaf_fields(cls, path: str = ""):
    """(dotted key, field, type) of every leaf field of `cls`, sections and NAME tables opened."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        key = f"{path}.{f.name}" if path else f.name
        inner = _optional_inner(tp) if typing.get_origin(tp) in (typing.Union, types.UnionType) else tp
        if dataclasses.is_dataclass(inner):
            yield from leaf_fields(inner, key)
        elif typing.get_origin(inner) is dict:
            yield from leaf_fields(typing.get_args(inner)[1], key + ".NAME")
        else:
            yield key, f, inner


def describe_defaults(cls) -> dict[str, str]:
    """dotted key -> default text (see default_text), for every leaf field of `cls`."""
    return {key: default_text(f) for key, f, _ in leaf_fields(cls)}


def describe(cls) -> list[tuple[str, str, str]]:
    """(dotted key, type, doc) rows for the README's field table and `warp-pd fields`."""
    return [(key, _type_name(tp), f.metadata.get("doc", "")) for key, f, tp in leaf_fields(cls)]
