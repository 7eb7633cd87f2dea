"""Closed, open and half-open ranges of numbers: the flags' (:data:`scripts.argcheck.RANGES`) and
the experiment tree's keys' (:data:`scripts.config_ranges.TREE_RANGES`), one type for both."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["AT_LEAST_1", "FRACTION", "LETHAL_TAU", "NON_NEGATIVE", "POSITIVE", "SEED", "TRIALS", "WORKERS", "Range"]


@dataclass(frozen=True)
class Range:
    """``lo <= v <= hi`` (``<`` where open); ``None`` leaves that side unbounded."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, v: float) -> bool:
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))

    def __str__(self) -> str:
        def fmt(v: float) -> str:
            return str(v) if isinstance(v, int) else f"{v:g}"

        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {fmt(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {fmt(self.hi)}"
        return f"in {'(' if self.lo_open else '['}{fmt(self.lo)}, {fmt(self.hi)}{')' if self.hi_open else ']'}"


POSITIVE = Range(0.0, lo_open=True)
AT_LEAST_1 = Range(1)
FRACTION = Range(0.0, 1.0)
NON_NEGATIVE = Range(0.0)
SEED = Range(0, 2**32 - 1)
TRIALS = Range(1, 10000)  #: trials per method or chain
WORKERS = Range(1, 256)  #: parallel processes
LETHAL_TAU = Range(0.0, 1.0, hi_open=True)  #: tau below this is lethal
