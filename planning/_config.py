"""Loading frozen configuration dataclasses from dicts and YAML, refusing unknown keys by name."""

from __future__ import annotations

import dataclasses
import os
from typing import Any, Mapping, TypeVar

T = TypeVar("T")


def config_from_dict(cls: type[T], data: Mapping[str, Any] | None) -> T:
    """Build the dataclass ``cls`` from ``data``; unknown keys raise ``ValueError`` naming them."""
    if data is None:
        return cls()
    if not isinstance(data, Mapping):
        raise ValueError(f"{cls.__name__} expects a mapping, got {type(data).__name__}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ValueError(f"{cls.__name__}: unknown key(s) {unknown}; known keys are {sorted(names)}")
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name in data:
            value = data[f.name]
            if isinstance(value, list):
                value = tuple(value)
            kwargs[f.name] = value
    return cls(**kwargs)


def config_from_yaml(cls: type[T], path: str | os.PathLike) -> T:
    """Read a YAML mapping from ``path`` and build ``cls`` from it (see :func:`config_from_dict`)."""
    import yaml

    with open(path, "r", encoding="utf-8") as fh:
        data = yaml.safe_load(fh) or {}
    return config_from_dict(cls, data)


def check_positive(owner: str, **values: float) -> None:
    """Raise ``ValueError`` for the first value that is not a positive finite number."""
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and v > 0 and v == v and v != float("inf")):
            raise ValueError(f"{owner}.{name} must be a positive number, got {v!r}")
