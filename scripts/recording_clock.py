"""Rates of the trial recordings (:mod:`scripts.recording`) and the sim-time cadence they keep."""

from __future__ import annotations

import math

#: planar slip (m) drawn fully red on the touchdown markers (about twice the ice's median slip)
SLIP_RED_M = 0.05
TF_HZ = 50.0
MAP_HZ = 1.0
IMAGE_HZ = 2.0
VIDEO_FPS = 10.0
VIDEO_SIZE = (320, 240)


class Every:
    """True once per period of sim time (the first call included)."""

    def __init__(self, hz: float) -> None:
        self.period_s = 1.0 / hz
        self.next_s = -math.inf

    def due(self, t_s: float) -> bool:
        if t_s + 1e-9 < self.next_s:
            return False
        # keep the cadence; after a gap (or at the start) restart it from now
        self.next_s = t_s + self.period_s if self.next_s + self.period_s <= t_s else self.next_s + self.period_s
        return True
