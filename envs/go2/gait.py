"""Phase-clock trot with early/late contact handling (per-leg contact state machine).

Phases are fractions of the gait period in [0, 1); a leg is in planned stance while its
phase is below ``duty``. Leg order FL, FR, RL, RR; trot pairs (FL, RR) and (FR, RL).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SWING, STANCE, LATE = 0, 1, 2  # LATE: planned stance reached, touchdown not yet detected


@dataclass(frozen=True)
class GaitConfig:
    """Trot timing and contact handling.

    period_s: gait period, s (2.2 Hz by default); duty: stance fraction of the period;
    offsets: per-leg phase offsets (FL, FR, RL, RR); swing_height_m: swing apex above
    the higher end point, m; early_contact_progress: swing progress after which a
    detected contact ends the swing early; contact_force_n: estimated upward foot force,
    N, that counts as touchdown; late_descent_m_s, late_max_depth_m: how a late foot keeps
    reaching down (speed, m/s; extra depth, m); late_max_s: after this long, s, a late
    foot is taken as in stance anyway.
    """

    period_s: float = 0.45
    duty: float = 0.55
    offsets: tuple[float, float, float, float] = (0.0, 0.5, 0.5, 0.0)
    swing_height_m: float = 0.08
    early_contact_progress: float = 0.6
    contact_force_n: float = 12.0
    late_descent_m_s: float = 0.4
    late_max_depth_m: float = 0.08
    late_max_s: float = 0.08

    def __post_init__(self) -> None:
        if self.period_s <= 0:
            raise ValueError(f"period_s must be > 0, got {self.period_s}")
        if not 0.3 <= self.duty < 1.0:
            raise ValueError(f"duty must be in [0.3, 1), got {self.duty}")
        if len(self.offsets) != 4:
            raise ValueError(f"offsets needs 4 values (FL, FR, RL, RR), got {self.offsets}")
        if self.swing_height_m <= 0:
            raise ValueError(f"swing_height_m must be > 0, got {self.swing_height_m}")

    @property
    def stance_s(self) -> float:
        return self.period_s * self.duty

    @property
    def swing_s(self) -> float:
        return self.period_s * (1.0 - self.duty)


def _frozen(values: list, dtype) -> np.ndarray:
    a = np.array(values, dtype=dtype)
    a.setflags(write=False)
    return a


class GaitClock:
    """Phase clock plus per-leg contact state (SWING, STANCE, LATE).

    ``mode``, ``touchdown_event`` and ``liftoff_event`` are (4,) arrays built when read
    (read-only: the clock keeps its state in lists, which the control tick reads directly);
    ``any_touchdown`` says whether the last tick had a touchdown without building one.
    """

    def __init__(self, config: GaitConfig = GaitConfig()) -> None:
        self.config = config
        self._offsets = np.asarray(config.offsets, dtype=float)
        self.reset()

    def reset(self) -> None:
        """All four feet in stance, clock at 0."""
        self.t_s = 0.0
        self._mode = [STANCE] * 4
        self.late_since_s = np.zeros(4)
        self._td = self._lo = [False] * 4
        self._stance_planned_seen = [True] * 4
        self.standing = True

    @property
    def mode(self) -> np.ndarray:
        """(4,) int: SWING, STANCE or LATE per leg."""
        return _frozen(self._mode, int)

    @property
    def touchdown_event(self) -> np.ndarray:
        """(4,) bool: legs that touched down at the last tick."""
        return _frozen(self._td, bool)

    @property
    def liftoff_event(self) -> np.ndarray:
        """(4,) bool: legs that lifted off at the last tick."""
        return _frozen(self._lo, bool)

    @property
    def any_touchdown(self) -> bool:
        """Whether any leg touched down at the last tick."""
        return True in self._td

    def phases(self) -> np.ndarray:
        """(4,) leg phases in [0, 1)."""
        return (self.t_s / self.config.period_s + self._offsets) % 1.0

    def planned_stance(self) -> np.ndarray:
        """(4,) bool: the clock's stance plan (all True while standing)."""
        if self.standing:
            return np.ones(4, dtype=bool)
        return self.phases() < self.config.duty

    def swing_progress(self) -> np.ndarray:
        """(4,) in [0, 1]: progress through the swing (1 in stance)."""
        ph = self.phases()
        c = self.config
        return np.where(ph < c.duty, 1.0, (ph - c.duty) / (1.0 - c.duty))

    def swing_progress_list(self) -> list[float]:
        """:meth:`swing_progress` as plain floats (the same arithmetic, without numpy's per-call cost)."""
        c = self.config
        base = self.t_s / c.period_s
        duty = c.duty
        out = []
        for off in c.offsets:
            ph = (base + off) % 1.0
            out.append(1.0 if ph < duty else (ph - duty) / (1.0 - duty))
        return out

    def stance_progress(self) -> np.ndarray:
        """(4,) in [0, 1]: progress through the planned stance (1 in swing)."""
        ph = self.phases()
        return np.where(ph < self.config.duty, ph / self.config.duty, 1.0)

    def advance(
        self, dt_s: float, contact_est: np.ndarray | list[bool], walking: bool
    ) -> tuple[list[int], list[bool], list[bool]]:
        """Advance the clock by ``dt_s`` and update the contact state machine.

        contact_est: (4,) bool proprioceptive touchdown estimate (an array or a list).
        walking: False parks the gait in four-foot stance at the next instant all four
        feet are in stance. Returns ``mode``, ``touchdown_event`` and ``liftoff_event``
        as lists (the attributes hold the same as arrays).
        """
        c = self.config
        mode = list(self._mode)
        no_event = [False] * 4
        if self.standing and not walking:
            self._td = self._lo = no_event
            return mode, no_event, no_event
        duty = c.duty
        if self.standing and walking:
            self.standing = False
            self.t_s = 0.0
        elif not walking and all(m == STANCE for m in mode) and bool(np.all(self.phases() < duty)):
            self.standing = True
            self._td = self._lo = no_event
            return mode, no_event, no_event
        self.t_s += dt_s
        t = self.t_s
        base = t / c.period_s
        contact = contact_est.tolist() if isinstance(contact_est, np.ndarray) else list(contact_est)
        td = [False] * 4
        lo = [False] * 4
        for i in range(4):
            ph = (base + c.offsets[i]) % 1.0
            planned = ph < duty
            m = mode[i]
            if m == STANCE:
                if planned:
                    self._stance_planned_seen[i] = True
                elif self._stance_planned_seen[i]:
                    mode[i] = SWING
                    lo[i] = True
            elif m == SWING:
                if planned:
                    if contact[i]:
                        mode[i] = STANCE
                        td[i] = True
                    else:
                        mode[i] = LATE
                        self.late_since_s[i] = t
                elif (ph - duty) / (1.0 - duty) >= c.early_contact_progress and contact[i]:
                    mode[i] = STANCE  # early touchdown: stance until the planned liftoff
                    td[i] = True
                    self._stance_planned_seen[i] = False
            else:  # LATE
                if contact[i] or t - self.late_since_s[i] >= c.late_max_s:
                    mode[i] = STANCE
                    td[i] = True
                elif not planned:
                    mode[i] = SWING  # never found ground: swing again
        self._mode = mode
        self._td, self._lo = td, lo
        return list(mode), list(td), list(lo)
