"""Frozen configuration dataclasses from mappings and YAML files, unknown keys refused by name.

Every configuration class in this project is a frozen dataclass with the paper's (or our
documented) defaults. :class:`ConfigMixin` gives each one ``from_dict``, ``from_yaml`` and
``to_dict``: a key the class does not have is an error that names it and lists the known
keys; a field whose default is itself a dataclass accepts a nested mapping; a list given
for a tuple-valued field becomes a tuple (YAML has no tuples). Imports nothing heavy, so
``planning/`` uses it too.
"""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Mapping, TypeVar

T = TypeVar("T")


def config_from_dict(cls: type[T], data: Mapping[str, Any] | None, base: T | None = None) -> T:
    """Build the dataclass ``cls`` from ``data`` (None: all defaults); keys ``data`` leaves out
    keep their value in ``base`` (default: the class defaults)."""
    if data is None:
        return cls() if base is None else base
    if not isinstance(data, Mapping):
        raise ValueError(f"{cls.__name__} expects a mapping, got {type(data).__name__}")
    by_name = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(str(k) for k in data if k not in by_name)
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown key(s) {unknown}; known keys are {sorted(by_name)}")
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        f = by_name[key]
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default) and isinstance(value, Mapping):
            # a nested mapping overrides the field's default, which may differ from its class's
            value = config_from_dict(type(default), value, base=default)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    return cls(**kwargs) if base is None else dataclasses.replace(base, **kwargs)


def config_from_yaml(cls: type[T], path: str | os.PathLike) -> T:
    """Read one YAML mapping from ``path`` and build ``cls`` from it."""
    import yaml

    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh)
    if data is not None and not isinstance(data, Mapping):
        raise ValueError(f"{path}: expected a mapping of {cls.__name__} keys, got {type(data).__name__}")
    return config_from_dict(cls, data)


def config_to_dict(obj: Any) -> dict[str, Any]:
    """Plain (YAML/JSON-ready) dict of a config dataclass: tuples become lists, nested configs dicts."""

    def plain(v: Any) -> Any:
        if dataclasses.is_dataclass(v):
            return {f.name: plain(getattr(v, f.name)) for f in dataclasses.fields(v)}
        if isinstance(v, (tuple, list)):
            return [plain(x) for x in v]
        if isinstance(v, Mapping):
            return {k: plain(x) for k, x in v.items()}
        return v

    return plain(obj)


class ConfigMixin:
    """``from_dict`` / ``from_yaml`` / ``to_dict`` for a frozen configuration dataclass."""

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any] | None) -> T:
        """Build from a mapping; unknown keys are refused by name."""
        return config_from_dict(cls, data)

    @classmethod
    def from_yaml(cls: type[T], path: str | os.PathLike) -> T:
        """Build from a YAML file holding one mapping."""
        return config_from_yaml(cls, path)

    def to_dict(self) -> dict[str, Any]:
        return config_to_dict(self)
