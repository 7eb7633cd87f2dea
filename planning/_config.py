"""Argument checks shared by the planning configuration dataclasses (loading: common.config)."""

from __future__ import annotations


def check_positive(owner: str, **values: float) -> None:
    """Raise ``ValueError`` for the first value that is not a positive finite number."""
    for name, v in values.items():
        if not (isinstance(v, (int, float)) and v > 0 and v == v and v != float("inf")):
            raise ValueError(f"{owner}.{name} must be a positive number, got {v!r}")
