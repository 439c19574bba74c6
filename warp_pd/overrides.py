"""`--set section.key=value` overrides: applied to a parsed scenario table, and written into
its TOML text by a TOML editor so that the stored scenario.toml keeps comments and layout."""

from __future__ import annotations

import tomllib
from collections.abc import MutableMapping

import tomlkit

from .errors import ConfigError


def parse_override(item: str) -> tuple[list[str], object]:
    """`section.key=value`, the value read as TOML (a bare word is taken as a string)."""
    if "=" not in item:
        raise ConfigError(item, "an override must look like section.key=value")
    key, raw = item.split("=", 1)
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key.strip().split("."), value


def apply_overrides(table: dict, overrides: list[str]) -> dict:
    for item in overrides:
        keys, value = parse_override(item)
        node = table
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ConfigError(".".join(keys), f"`{k}` is not a table")
        node[keys[-1]] = value
    return table


def override_text(text: str, source: str, overrides: list[str]) -> str:
    """The scenario's TOML text with the overrides written into it by a TOML editor (tomlkit),
    so that comments, layout and every string form survive; a comment line says where it
    came from."""
    doc = tomlkit.parse(text)
    for item in overrides:
        keys, value = parse_override(item)
        node = doc
        for k in keys[:-1]:
            if k not in node:
                node[k] = tomlkit.table()
            node = node[k]
            if not isinstance(node, MutableMapping):
                raise ConfigError(".".join(keys), f"`{k}` is not a table")
        node[keys[-1]] = value
    origin = f"{source} with --set " + " --set ".join(overrides)
    return "# " + origin.encode("unicode_escape").decode("ascii") + "\n" + tomlkit.dumps(doc)
