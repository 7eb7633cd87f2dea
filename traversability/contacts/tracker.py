"""Foot contacts from proprioception: touchdown/liftoff detection per foot (paper Sec. III-B).

Each foot is tracked independently from touchdown ``t_td`` to liftoff ``t_lo``; at
liftoff its stance samples become a :class:`~traversability.contacts.outcome.ContactOutcome`
with the five indicators (:mod:`traversability.contacts.outcome`; settings in
:mod:`traversability.contacts.config`, re-exported here with the outcome types).

Contact detection, chosen by ``ContactTrackerConfig.contact_source``:

* ``"sensor"`` (default): from the foot-force sensor. A sample's ``contact_flags`` are the
  sensor's hysteresis on the measured foot force (touchdown at the first reading above its
  touchdown threshold, liftoff at the first reading below its liftoff threshold; the Go2
  side computes them, ``envs/foot_sensor.py`` in simulation). A sensor reports late: the
  flags describe ``ProprioSample.contact_stamp_s`` (the measurement time), so the tracker
  holds the newest samples until flags for their instant arrive and assigns each flag to
  the sample it describes. A foot the flags unload for at most ``sensor_bounce_s`` (20 ms,
  calibrated by ``scripts/calibrate_foot_sensor.py`` on walks no reported figure uses)
  before loading again bounced at impact and stays in stance (flags that come without a
  ``foot_force`` are taken as final stance states, with no look-ahead). t_td is therefore the stamp of the first sample the sensor saw loaded,
  and t_lo that of the first it saw unloaded after the stance (the liftoff sample, which
  the contact includes, below), not the stamps at which the reports came in. A sample
  without flags (no sensor) falls back to the torque rule below; :attr:`ContactTracker.
  fallback_samples` counts those samples, :attr:`ContactTracker.sensor_samples` the others.
* ``"torque"``: the torque rule below, whatever the samples carry (today's rule).

The torque rule uses the estimated normal GRF with hysteresis: touchdown when ``F_n`` rises above
``touchdown_force_n`` (default 20 N), liftoff when it falls below ``liftoff_force_n``
(default 10 N). A Go2 (15 kg) in a trot carries 60-80 N per stance foot; the estimate of an
unloaded swinging leg reads up to ~+-12 N (leg weight and inertia are not compensated), so
the band sits between the two. Because a swing controller may set a foot down lightly and
load it only later, and a foot landing on ice slides before it stops, a *light contact* is
also accepted (ours): ``F_n > light_touch_force_n`` while the foot is still (odom speed from
:meth:`ProprioSample.foot_vel_odom` below ``still_foot_speed_m_per_s``) or within
``contact_height_band_m`` of the height at which that foot last stood. A light contact
starts a stance and holds it; liftoff needs ``F_n < liftoff_force_n``, no light contact
and a moving foot (or a missing speed). Setting both gate parameters to 0 leaves the plain
force hysteresis. (A swing foot that halts in mid-air while its torques read a few newtons
of push would count as touching down; at walking speeds swing feet move at > 0.6 m/s.)
A contact's samples are those from the touchdown sample to the liftoff sample, both
included. The indicator definitions are the paper's whichever detection is used: only
t_td and t_lo move.

GRF estimator (``grf_estimator``): ``"torque"`` (default, the paper's Eq.
paper_damped_grf on the measured torques) or ``"realised"`` (the torques minus the leg's
dynamics, :mod:`traversability.grf_realised`; needs a ``LegDynamicsGrf`` passed to the
tracker). When a ``LegDynamicsGrf`` is given, every outcome also carries the realised
mean F_n and traction index beside the chosen estimator's (``realised_*``). With the compiled GRF
estimate (``GrfConfig.backend: compiled``) and no ``LegDynamicsGrf``, the tracker runs its
queues, stance rows and per-sample steps in kernels (:mod:`traversability.contacts.tracker_compiled`),
with the same outcomes bit for bit. A foot already in stance at the first sample after construction or
:meth:`ContactTracker.reset` has no observed touchdown; that contact is dropped.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any, Optional

import numpy as np

from common.fastnp import array_sum
from traversability.contacts.config import CONTACT_SOURCES, GRF_ESTIMATORS, ContactTrackerConfig
from traversability.contacts.grf import (
    GrfEstimate,
    check_positive,
    estimate_grf,
    estimate_grf_like,
    load_compiled_grf,
)
from traversability.contacts.outcome import (
    _WINDOW_TOL_S,
    GO2_MASS_KG,
    ContactOutcome,
    StanceRecord,
    _record_from_rows,
    outcome_from_stance,
    summarize_outcomes,
)
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker_compiled import CompiledSensorPath, load_compiled_tracker

__all__ = [
    "CONTACT_SOURCES",
    "GO2_MASS_KG",
    "GRF_ESTIMATORS",
    "ContactOutcome",
    "ContactTracker",
    "ContactTrackerConfig",
    "StanceRecord",
    "outcome_from_stance",
    "summarize_outcomes",
]


class ContactTracker:
    """Detects touchdown and liftoff per foot and emits a :class:`ContactOutcome` at liftoff.

    Feed samples in time order with :meth:`update`. The support plane of each sample is
    fitted to the feet in stance: the contact flags that describe the sample when present,
    otherwise the tracker's hysteresis state before this sample. ``realised_grf`` (a
    :class:`traversability.grf_realised.LegDynamicsGrf`) adds the realised-force option.
    """

    def __init__(
        self,
        config: ContactTrackerConfig = ContactTrackerConfig(),
        robot_mass_kg: float = GO2_MASS_KG,
        g: float = 9.81,
        realised_grf: Any = None,
    ) -> None:
        if not isinstance(config, ContactTrackerConfig):
            raise TypeError(f"ContactTracker needs a ContactTrackerConfig, got {type(config).__name__}")
        check_positive("ContactTracker", "robot_mass_kg", robot_mass_kg)
        check_positive("ContactTracker", "g", g)
        if config.grf_estimator == "realised" and realised_grf is None:
            raise ValueError(
                "ContactTrackerConfig.grf_estimator = 'realised' needs a LegDynamicsGrf "
                "(ContactTracker(realised_grf=...))"
            )
        self.config = config
        #: wall time of compiling or loading the compiled GRF kernels here, ms (0: the reference)
        self.kernel_load_ms = load_compiled_grf() if config.grf.backend == "compiled" else 0.0
        self.robot_mass_kg = float(robot_mass_kg)
        self.g = float(g)
        self.realised_grf = realised_grf
        # the compiled estimate without the realised force: state and per-sample path in kernels
        self._compiled: Optional[CompiledSensorPath] = None
        if config.grf.backend == "compiled" and realised_grf is None:
            self._compiled = CompiledSensorPath(config, self.robot_mass_kg, self.g)
            self.kernel_load_ms += load_compiled_tracker()
        self.reset()

    def reset(self) -> None:
        """Forget all state: the next sample is treated as the first one."""
        self._last_stamp: Optional[float] = None
        if self._compiled is not None:  # the kernels' arrays hold the queues and rows; two of them stand for both
            self._compiled.reset()
            self._in_stance, self._stand_z = self._compiled.in_stance, self._compiled.stand_z
        else:
            self._in_stance = np.zeros(4, dtype=bool)
            self._stand_z = [math.nan] * 4  # foot height (odom) at each foot's latest stance sample
            # per foot: the rows of the ongoing stance (None in swing), and whether its touchdown was seen
            self._rows: list[Optional[list[tuple[float, ...]]]] = [None] * 4
            self._observed = np.zeros(4, dtype=bool)
            self._started = False  # a sample has been given a stance state
            self._pending: deque[ProprioSample] = deque()  # samples waiting for the flags of their instant
            # samples with their raw flags and bounce window, awaiting the look-ahead
            self._flagged: deque[tuple[ProprioSample, np.ndarray, float]] = deque()
            self._resolved_stamp = -np.inf
        #: samples whose contact state came from the foot-force sensor's flags / the torque rule
        self.sensor_samples = 0
        self.fallback_samples = 0
        if self.realised_grf is not None:
            self.realised_grf.reset()

    @property
    def in_stance(self) -> np.ndarray:
        """Current stance state per foot (a copy), (4,) bool."""
        return self._in_stance.copy()

    def _torque_rule(self, sample: ProprioSample, fn: np.ndarray) -> np.ndarray:
        cfg = self.config
        if cfg.still_foot_speed_m_per_s > 0:
            still = np.linalg.norm(sample.foot_vel_odom(), axis=1) < cfg.still_foot_speed_m_per_s
        else:
            still = np.zeros(4, dtype=bool)  # a missing speed also compares False
        near = np.abs(sample.foot_pos_odom[:, 2] - np.array(self._stand_z)) < cfg.contact_height_band_m
        light = (fn > cfg.light_touch_force_n) & (still | near)
        state = self._in_stance.copy()
        for leg in range(4):
            if not np.isfinite(fn[leg]):
                continue  # no force this tick: keep the previous state
            if state[leg]:
                state[leg] = not (fn[leg] < cfg.liftoff_force_n and not light[leg] and not still[leg])
            else:
                state[leg] = bool(fn[leg] > cfg.touchdown_force_n or light[leg])
        return state

    def update(self, sample: ProprioSample) -> list[ContactOutcome]:
        """Process one sample; return the outcomes of the contacts that lifted off.

        With late sensor flags the liftoff is that of an earlier sample (the one the flags
        describe); the outcomes come out as soon as the flags for it arrive.
        """
        if not isinstance(sample, ProprioSample):
            raise TypeError(f"ContactTracker.update needs a ProprioSample, got {type(sample).__name__}")
        if self._last_stamp is not None and sample.stamp_s <= self._last_stamp:
            raise ValueError(
                f"ContactTracker.update: stamps must increase; got {sample.stamp_s} after {self._last_stamp}"
            )
        self._last_stamp = sample.stamp_s
        if self._compiled is not None:
            return self._update_compiled(sample)
        outcomes: list[ContactOutcome] = []
        if self.config.contact_source == "sensor" and sample.contact_flags is not None:
            self.sensor_samples += 1
            self._pending.append(sample)
            t_c = sample.contact_stamp_s
            if t_c <= self._resolved_stamp + _WINDOW_TOL_S:
                return outcomes  # a repeated report (sensor warming up): nothing new
            self._resolved_stamp = t_c
            while self._pending and (
                self._pending[0].stamp_s <= t_c + _WINDOW_TOL_S
                or len(self._pending) > self.config.max_sensor_delay_samples
            ):
                s = self._pending.popleft()
                # a sample older than the instant the flags describe had no report: keep the last flags
                if s.stamp_s >= t_c - _WINDOW_TOL_S:
                    raw = sample.contact_flags
                else:
                    raw = self._flagged[-1][1] if self._flagged else self._in_stance.copy()
                # raw sensor flags (they come with the force) are debounced; other flags are final
                bounce = self.config.sensor_bounce_s if sample.foot_force is not None else 0.0
                self._flagged.append((s, raw, bounce))
            return self._resolve_flagged(final=False)
        self.fallback_samples += 1
        # the sensor stopped reporting: what waited keeps the last flags, then the torque rule
        while self._pending:
            raw = self._flagged[-1][1] if self._flagged else self._in_stance.copy()
            self._flagged.append((self._pending.popleft(), raw, 0.0))
        outcomes = self._resolve_flagged(final=True)
        est = estimate_grf(sample, self._in_stance, self.config.grf)
        state = self._torque_rule(sample, est.normal_n)
        # est's support plane is fitted to the stance before this sample, not to ``state``
        return outcomes + self._advance(sample, state, est, plane_of_state=bool(np.array_equal(state, self._in_stance)))

    def _update_compiled(self, sample: ProprioSample) -> list[ContactOutcome]:
        """:meth:`update`'s steps on the compiled path (:mod:`traversability.contacts.tracker_compiled`)."""
        path = self._compiled
        assert path is not None
        if self.config.contact_source == "sensor" and sample.contact_flags is not None:
            self.sensor_samples += 1
            return path.sensor_sample(sample)
        self.fallback_samples += 1
        outcomes = path.flush()
        est = estimate_grf(sample, self._in_stance, self.config.grf)
        return outcomes + path.advance(sample, self._torque_rule(sample, est.normal_n), est)

    def _resolve_flagged(self, final: bool) -> list[ContactOutcome]:
        """Give the flagged samples their stance state once ``sensor_bounce_s`` of flags lies ahead.

        A foot that the flags unload for at most ``sensor_bounce_s`` and then load again
        (a bounce at impact) stays in stance; otherwise liftoff is its first unloaded sample.
        """
        outcomes: list[ContactOutcome] = []
        while self._flagged and (
            final or self._flagged[-1][0].stamp_s >= self._flagged[0][0].stamp_s + self._flagged[0][2] - _WINDOW_TOL_S
        ):
            s, raw, bounce = self._flagged.popleft()
            state = raw.copy()
            # a foot in stance that the flags unload (on plain bools: 4 feet)
            if bounce > 0 and any(w and not r for w, r in zip(self._in_stance.tolist(), raw.tolist())):
                drop = self._in_stance & ~raw
                ahead = [r for x, r, _ in self._flagged if x.stamp_s <= s.stamp_s + bounce + _WINDOW_TOL_S]
                if ahead:
                    state |= drop & np.any(ahead, axis=0)
            outcomes += self._advance(s, state, estimate_grf(s, state, self.config.grf))
        return outcomes

    def _advance(
        self, sample: ProprioSample, state: np.ndarray, est: GrfEstimate, plane_of_state: bool = True
    ) -> list[ContactOutcome]:
        """Give ``sample`` its stance ``state``: extend, open and close the contacts.

        ``plane_of_state``: ``est``'s support plane was fitted to the feet of ``state`` (the
        realised-force option then reuses it instead of fitting it again)."""
        first = not self._started
        self._started = True
        nan = float("nan")
        realised_fn = realised_ft = [nan] * 4
        if self.realised_grf is not None:
            f_real = self.realised_grf.force_base(sample)
            # the same plane and conditioning as ``est`` (same sample and stance): only the force differs
            if plane_of_state:
                real = estimate_grf_like(sample, est, f_real, self.config.grf)
            else:
                real = estimate_grf(sample, state, self.config.grf, force_base=f_real)
            realised_fn, realised_ft = real.normal_n.tolist(), real.tangential_norm_n.tolist()
            if self.config.grf_estimator == "realised":
                est = real
        joint_power = np.abs(sample.tau * sample.dq)
        total = array_sum(joint_power)  # joint_power.sum()
        power = float(total) if math.isfinite(total) or np.all(np.isfinite(joint_power)) else nan
        speed = sample.base_speed_xy()
        # per-leg values as plain floats (the rows become float64 again in _record_from_rows)
        fn, ft, kappa = est.normal_n.tolist(), est.tangential_norm_n.tolist(), est.kappa.tolist()
        feet = sample.foot_pos_odom.tolist()
        stamp = sample.stamp_s
        was_l, now_l = self._in_stance.tolist(), state.tolist()
        outcomes: list[ContactOutcome] = []
        for leg in range(4):
            was, now = was_l[leg], now_l[leg]
            if not was and not now:
                continue
            if not was and now:  # at the very first sample the touchdown itself was not seen
                self._rows[leg], self._observed[leg] = [], not first
            rows = self._rows[leg]
            assert rows is not None  # a stance always has its rows
            p = feet[leg]
            rows.append(
                (
                    stamp,
                    p[0],
                    p[1],
                    p[2],
                    fn[leg],
                    ft[leg],
                    kappa[leg],
                    power,
                    speed,
                    realised_fn[leg],
                    realised_ft[leg],
                )
            )
            if was and not now:
                self._rows[leg] = None
                if self._observed[leg]:
                    outcomes.append(
                        outcome_from_stance(
                            _record_from_rows(leg, rows, self.realised_grf is not None),
                            self.config,
                            self.robot_mass_kg,
                            self.g,
                        )
                    )
        stand_z = self._stand_z
        for leg in range(4):  # each stance foot's finite height is its standing height
            z = feet[leg][2]
            if now_l[leg] and math.isfinite(z):
                stand_z[leg] = z
        self._in_stance = state
        return outcomes
