"""The one count of a run's exposure to unfavourable ground (DESIGN.md): E_bad, L, bad-ground time.

``E_bad`` is the percentage of foot touchdowns whose contact point lies on unfavourable
ground; ``L`` the length of the base's planar trajectory; ``bad_time_pct`` the share of
control ticks the base spends above unfavourable ground. The trials, the drive loop and the
Gymnasium env all count with :class:`Exposure`, so the three figures mean the same everywhere.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


def e_bad_pct(touchdowns: int, bad_touchdowns: int) -> float:
    """E_bad in percent; 0 before the first touchdown."""
    return 100.0 * bad_touchdowns / touchdowns if touchdowns else 0.0


@dataclass
class Exposure:
    """Running counts; feed it positions (every tick) and touchdowns (as they happen)."""

    touchdowns: int = 0
    bad_touchdowns: int = 0
    ticks: int = 0
    bad_ticks: int = 0
    path_length_m: float = 0.0
    last_xy: tuple[float, float] | None = None

    def start(self, x: float, y: float) -> None:
        """Where the trajectory starts (no length is added)."""
        self.last_xy = (float(x), float(y))

    def add_position(self, x: float, y: float, bad_ground: bool | None = None) -> None:
        """One tick's base position; ``bad_ground`` (if known) counts the tick as on bad ground."""
        if self.last_xy is not None:
            self.path_length_m += math.hypot(x - self.last_xy[0], y - self.last_xy[1])
        self.last_xy = (x, y)
        if bad_ground is not None:
            self.ticks += 1
            self.bad_ticks += bool(bad_ground)

    def add_touchdowns(self, n: int, n_bad: int) -> None:
        self.touchdowns += int(n)
        self.bad_touchdowns += int(n_bad)

    @property
    def e_bad_pct(self) -> float:
        return e_bad_pct(self.touchdowns, self.bad_touchdowns)

    @property
    def bad_time_pct(self) -> float:
        return 100.0 * self.bad_ticks / self.ticks if self.ticks else 0.0
