"""Argument checks shared by every configuration dataclass: one message format, naming the key."""

from __future__ import annotations

import math


def check_positive(owner: str, name: str, value: float, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` naming ``owner.name`` unless ``value`` is a finite number > 0 (>= 0)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    ok = not isinstance(value, bool) and math.isfinite(v) and (v >= 0 if allow_zero else v > 0)
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{owner}.{name} must be finite and {bound}, got {value!r}")
