"""Foot contacts from proprioception: touchdown/liftoff detection and the five indicators.

Paper, Sec. III-B. Each foot is tracked independently from touchdown ``t_td`` to liftoff
``t_lo``; at liftoff the contact yields the property vector (Eq. paper_property_vector)

    y = [d_slip (m), mean F_n (N), r_tr (-), CoT (-), touchdown loading rate (N/s)]

from Eqs. (paper_planar_foot_slip), (paper_mean_normal_grf), (paper_traction_index),
(paper_cost_of_transport) and (paper_touchdown_loading_rate), and the confidences listed
after them. Missing measurements give NaN in ``y`` and zero confidence; a contact whose
smallest confidence is below ``reject_below`` (0.25) is rejected.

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
  ``foot_force`` are taken as final stance states, with no look-ahead). t_td and t_lo are therefore the stamps of the first and last
  sample the sensor saw loaded, not the stamps at which the report came in. A sample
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
mean F_n and traction index beside the chosen estimator's (``realised_*``). A foot already in stance at the first sample after construction or
:meth:`ContactTracker.reset` has no observed touchdown; that contact is dropped.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np

from common.config import ConfigMixin

#: Go2 mass (kg): the sum of the URDF link masses
from traversability.contacts.grf import (
    GrfConfig,
    GrfEstimate,
    check_positive,
    estimate_grf,
    estimate_grf_like,
)
from traversability.contacts.indicators import INDICATORS
from traversability.contacts.proprio import FOOT_NAMES, ProprioSample

GO2_MASS_KG = 15.017
#: values of ``ContactTrackerConfig.contact_source`` and ``.grf_estimator``
CONTACT_SOURCES: tuple[str, ...] = ("sensor", "torque")
GRF_ESTIMATORS: tuple[str, ...] = ("torque", "realised")
#: tolerance when testing whether a stamp lies in the touchdown window (s)
_WINDOW_TOL_S = 1e-9


@dataclass(frozen=True)
class ContactTrackerConfig(ConfigMixin):
    """Contact detection and indicator settings (defaults: DESIGN.md).

    * ``n_min_samples`` (N_min): stance samples for full slip confidence.
    * ``kappa_min``: Jacobian conditioning ratio for full force confidence.
    * ``v_min_m_per_s``: mean planar base speed below which CoT gets zero confidence.
    * ``eps_f_n`` (eps_F, N): regulariser of the traction index.
    * ``reject_below``: a contact with min confidence below this is rejected.
    * ``loading_window_s``: length of the touchdown window for the loading rate (s).
    * ``touchdown_force_n`` / ``liftoff_force_n``: hysteresis thresholds on F_n (N).
    * ``light_touch_force_n``, ``still_foot_speed_m_per_s``, ``contact_height_band_m``: the
      light-contact gate (module docstring); 0 turns the speed or the height cue off.
    * ``grf``: :class:`GrfConfig` (damping mu, support-plane checks).
    * ``contact_source``: ``"sensor"`` (contact flags of the foot-force sensor, torque rule
      where a sample has none) or ``"torque"`` (the torque rule only); module docstring.
    * ``grf_estimator``: ``"torque"`` (the paper's) or ``"realised"`` (module docstring).
    * ``max_sensor_delay_samples``: most samples held while waiting for late flags.
    * ``sensor_bounce_s``: an unload of the sensor flags at most this long between two
      loaded samples is a bounce, not a liftoff (s; 0 = off).
    """

    n_min_samples: int = 25
    kappa_min: float = 0.1
    v_min_m_per_s: float = 0.05
    eps_f_n: float = 1.0
    reject_below: float = 0.25
    loading_window_s: float = 0.05
    touchdown_force_n: float = 20.0
    liftoff_force_n: float = 10.0
    still_foot_speed_m_per_s: float = 0.1
    light_touch_force_n: float = 2.0
    contact_height_band_m: float = 0.03
    grf: GrfConfig = field(default_factory=GrfConfig)
    contact_source: str = "sensor"
    grf_estimator: str = "torque"
    max_sensor_delay_samples: int = 8
    sensor_bounce_s: float = 0.02

    def __post_init__(self) -> None:
        name = "ContactTrackerConfig"
        for key, allowed in (("contact_source", CONTACT_SOURCES), ("grf_estimator", GRF_ESTIMATORS)):
            if getattr(self, key) not in allowed:
                raise ValueError(f"{name}.{key} must be one of {list(allowed)}, got {getattr(self, key)!r}")
        m = self.max_sensor_delay_samples
        if not isinstance(m, (int, np.integer)) or isinstance(m, bool) or m < 1:
            raise ValueError(f"{name}.max_sensor_delay_samples must be an integer >= 1, got {m!r}")
        if not isinstance(self.n_min_samples, (int, np.integer)) or self.n_min_samples < 1:
            raise ValueError(f"{name}.n_min_samples must be an integer >= 1, got {self.n_min_samples!r}")
        for key in ("kappa_min", "v_min_m_per_s", "eps_f_n", "loading_window_s", "touchdown_force_n"):
            check_positive(name, key, getattr(self, key))
        for key in (
            "liftoff_force_n",
            "sensor_bounce_s",
            "still_foot_speed_m_per_s",
            "light_touch_force_n",
            "contact_height_band_m",
        ):
            check_positive(name, key, getattr(self, key), allow_zero=True)
        if not (0.0 <= self.reject_below <= 1.0):
            raise ValueError(f"{name}.reject_below must be in [0, 1], got {self.reject_below!r}")
        if self.liftoff_force_n >= self.touchdown_force_n:
            raise ValueError(
                f"{name}: liftoff_force_n ({self.liftoff_force_n}) must be below "
                f"touchdown_force_n ({self.touchdown_force_n}) for hysteresis"
            )
        if not isinstance(self.grf, GrfConfig):
            raise TypeError(f"{name}.grf must be a GrfConfig, got {type(self.grf).__name__}")


def _readonly(a: Any, dtype: Any = np.float64) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ContactOutcome:
    """One completed foot contact: where and when, the five indicators and confidences.

    ``y`` and ``c`` are (5,) in the order of ``INDICATORS``; ``y`` is NaN where missing
    (then ``c`` is 0). ``n_samples`` is N_k (stance samples), ``n_force_samples`` N_F,k
    (valid force samples) and ``n_touchdown_samples`` N_k^td (force samples in the window).
    """

    foot: int
    foot_name: str
    touchdown_s: float
    liftoff_s: float
    touchdown_pos_odom: np.ndarray
    y: np.ndarray
    c: np.ndarray
    n_samples: int
    n_force_samples: int
    n_touchdown_samples: int
    rejected: bool
    #: mean F_n (N) and traction index of the realised-force option (NaN without it)
    realised_mean_normal_grf_n: float = float("nan")
    realised_traction_index: float = float("nan")

    @property
    def planar_slip_m(self) -> float:
        """d_slip, Eq. (paper_planar_foot_slip), m."""
        return float(self.y[0])

    @property
    def mean_normal_grf_n(self) -> float:
        """Mean normal GRF, Eq. (paper_mean_normal_grf), N."""
        return float(self.y[1])

    @property
    def traction_index(self) -> float:
        """r_tr, Eq. (paper_traction_index), dimensionless."""
        return float(self.y[2])

    @property
    def cost_of_transport(self) -> float:
        """CoT, Eq. (paper_cost_of_transport), dimensionless."""
        return float(self.y[3])

    @property
    def loading_rate_n_per_s(self) -> float:
        """Touchdown loading rate, Eq. (paper_touchdown_loading_rate), N/s."""
        return float(self.y[4])

    @property
    def stance_duration_s(self) -> float:
        return self.liftoff_s - self.touchdown_s

    def confidence(self, indicator: str) -> float:
        """The confidence of the indicator named ``indicator`` (one of ``INDICATORS``)."""
        if indicator not in INDICATORS:
            raise KeyError(f"unknown indicator {indicator!r}; known: {list(INDICATORS)}")
        return float(self.c[INDICATORS.index(indicator)])

    def as_dict(self) -> dict[str, Any]:
        """JSON-friendly dict (NaN kept as float NaN)."""
        out: dict[str, Any] = {
            "foot": self.foot,
            "foot_name": self.foot_name,
            "touchdown_s": self.touchdown_s,
            "liftoff_s": self.liftoff_s,
            "touchdown_pos_odom": self.touchdown_pos_odom.tolist(),
            "n_samples": self.n_samples,
            "n_force_samples": self.n_force_samples,
            "n_touchdown_samples": self.n_touchdown_samples,
            "rejected": self.rejected,
        }
        for i, name in enumerate(INDICATORS):
            out[name] = float(self.y[i])
            out[f"c_{name}"] = float(self.c[i])
        return out


@dataclass(frozen=True, eq=False)
class StanceRecord:
    """The per-sample series of one stance, touchdown to liftoff inclusive (N samples).

    ``normal_n`` (N) and ``tangential_norm_n`` (N) are NaN where no force was estimated;
    ``kappa`` is the Jacobian conditioning ratio; ``power_abs_w`` is sum_j |tau_j dq_j| over
    the 12 joints (W); ``speed_xy_m_per_s`` the planar base speed; NaN = missing.
    """

    foot: int
    stamps_s: np.ndarray  # (N,)
    foot_pos_odom: np.ndarray  # (N, 3)
    normal_n: np.ndarray  # (N,)
    tangential_norm_n: np.ndarray  # (N,)
    kappa: np.ndarray  # (N,)
    power_abs_w: np.ndarray  # (N,)
    speed_xy_m_per_s: np.ndarray  # (N,)
    realised_normal_n: Optional[np.ndarray] = None  # (N,) realised-force option
    realised_tangential_norm_n: Optional[np.ndarray] = None  # (N,)

    def __post_init__(self) -> None:
        n = len(self.stamps_s)
        if n < 1:
            raise ValueError("StanceRecord needs at least one sample")
        if not 0 <= self.foot < 4:
            raise ValueError(f"StanceRecord.foot must be in 0..3, got {self.foot}")
        expected = {
            "stamps_s": (n,),
            "foot_pos_odom": (n, 3),
            "normal_n": (n,),
            "tangential_norm_n": (n,),
            "kappa": (n,),
            "power_abs_w": (n,),
            "speed_xy_m_per_s": (n,),
        }
        for key in ("realised_normal_n", "realised_tangential_norm_n"):
            if getattr(self, key) is not None:
                expected[key] = (n,)
        for key, shape in expected.items():
            arr = _readonly(getattr(self, key))
            if arr.shape != shape:
                raise ValueError(f"StanceRecord.{key} must have shape {shape}, got {arr.shape}")
            object.__setattr__(self, key, arr)
        if not np.all(np.isfinite(self.stamps_s)) or np.any(np.diff(self.stamps_s) <= 0):
            raise ValueError("StanceRecord.stamps_s must be finite and strictly increasing")


def _nanmean_or_nan(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(np.mean(x)) if x.size else float("nan")


def outcome_from_stance(
    record: StanceRecord,
    config: ContactTrackerConfig = ContactTrackerConfig(),
    robot_mass_kg: float = GO2_MASS_KG,
    g: float = 9.81,
) -> ContactOutcome:
    """The five indicators and confidences of one stance (Sec. III-B).

    * slip: ``||p(t_lo) - p(t_td)||_xy`` (m); ``c = min(1, N / N_min)``.
    * mean F_n over the N_F valid force samples (N); ``c = min(1, mean kappa / kappa_min)``.
    * traction ``mean ||F_t|| / (|mean F_n| + eps_F)``; ``c = c_Fn min(1, |mean F_n| / (10 eps_F))``.
    * CoT ``mean P_abs / (m g mean v_xy)``; ``c = [mean v_xy >= v_min]``.
    * loading rate ``(F_n(t_b) - F_n(t_a)) / (t_b - t_a)`` over the first and last valid force
      samples in ``[t_td, t_td + window]`` (N/s); ``c = [N_td >= 2] min(1, N_td / 3)
      min(1, mean kappa_td / kappa_min)``.
    """
    check_positive("outcome_from_stance", "robot_mass_kg", robot_mass_kg)
    check_positive("outcome_from_stance", "g", g)
    cfg = config
    y = np.full(5, np.nan)
    c = np.zeros(5)
    t = record.stamps_s
    n = len(t)

    p_td, p_lo = record.foot_pos_odom[0], record.foot_pos_odom[-1]
    if np.all(np.isfinite(p_td[:2])) and np.all(np.isfinite(p_lo[:2])):
        y[0] = float(np.linalg.norm(p_lo[:2] - p_td[:2]))
        c[0] = min(1.0, n / cfg.n_min_samples)

    valid = np.isfinite(record.normal_n) & np.isfinite(record.tangential_norm_n) & np.isfinite(record.kappa)
    n_force = int(valid.sum())
    if n_force:
        fn_mean, y[2] = _mean_normal_and_traction(record.normal_n[valid], record.tangential_norm_n[valid], cfg)
        kappa_mean = float(record.kappa[valid].mean())
        y[1] = fn_mean
        c[1] = min(1.0, kappa_mean / cfg.kappa_min)
        c[2] = c[1] * min(1.0, abs(fn_mean) / (10.0 * cfg.eps_f_n))
    realised = (float("nan"), float("nan"))
    if record.realised_normal_n is not None and record.realised_tangential_norm_n is not None:
        ok = np.isfinite(record.realised_normal_n) & np.isfinite(record.realised_tangential_norm_n)
        if ok.any():
            realised = _mean_normal_and_traction(
                record.realised_normal_n[ok], record.realised_tangential_norm_n[ok], cfg
            )

    power = _nanmean_or_nan(record.power_abs_w)
    speed = _nanmean_or_nan(record.speed_xy_m_per_s)
    if np.isfinite(power) and np.isfinite(speed) and speed > 0:
        y[3] = power / (robot_mass_kg * g * speed)
        c[3] = 1.0 if speed >= cfg.v_min_m_per_s else 0.0

    in_window = valid & (t <= t[0] + cfg.loading_window_s + _WINDOW_TOL_S)
    n_td = int(in_window.sum())
    if n_td >= 2:
        idx = np.flatnonzero(in_window)
        a, b = idx[0], idx[-1]
        y[4] = float((record.normal_n[b] - record.normal_n[a]) / (t[b] - t[a]))
        kappa_td = float(record.kappa[in_window].mean())
        c[4] = min(1.0, n_td / 3.0) * min(1.0, kappa_td / cfg.kappa_min)

    c = np.where(np.isfinite(y), np.clip(c, 0.0, 1.0), 0.0)
    return ContactOutcome(
        foot=record.foot,
        foot_name=FOOT_NAMES[record.foot],
        touchdown_s=float(t[0]),
        liftoff_s=float(t[-1]),
        touchdown_pos_odom=_readonly(p_td),
        y=_readonly(y),
        c=_readonly(c),
        n_samples=n,
        n_force_samples=n_force,
        n_touchdown_samples=n_td,
        rejected=bool(c.min() < cfg.reject_below),
        realised_mean_normal_grf_n=realised[0],
        realised_traction_index=realised[1],
    )


def _mean_normal_and_traction(fn: np.ndarray, ft: np.ndarray, cfg: ContactTrackerConfig) -> tuple[float, float]:
    """Mean F_n (Eq. paper_mean_normal_grf) and r_tr (Eq. paper_traction_index) of valid samples."""
    fn_mean = float(fn.mean())
    return fn_mean, float(ft.mean()) / (abs(fn_mean) + cfg.eps_f_n)


def _record_from_rows(foot: int, rows: list[tuple[float, ...]], realised: bool) -> StanceRecord:
    """Rows of (stamp, x, y, z, F_n, |F_t|, kappa, P_abs, v_xy, realised F_n, realised |F_t|)."""
    a = np.array(rows, dtype=np.float64)
    return StanceRecord(
        foot=foot,
        stamps_s=a[:, 0],
        foot_pos_odom=a[:, 1:4],
        normal_n=a[:, 4],
        tangential_norm_n=a[:, 5],
        kappa=a[:, 6],
        power_abs_w=a[:, 7],
        speed_xy_m_per_s=a[:, 8],
        realised_normal_n=a[:, 9] if realised else None,
        realised_tangential_norm_n=a[:, 10] if realised else None,
    )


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
        self.robot_mass_kg = float(robot_mass_kg)
        self.g = float(g)
        self.realised_grf = realised_grf
        self.reset()

    def reset(self) -> None:
        """Forget all state: the next sample is treated as the first one."""
        self._in_stance = np.zeros(4, dtype=bool)
        self._stand_z = np.full(4, np.nan)  # foot height (odom) at each foot's latest stance sample
        # per foot: the rows of the ongoing stance (None in swing), and whether its touchdown was seen
        self._rows: list[Optional[list[tuple[float, ...]]]] = [None] * 4
        self._observed = np.zeros(4, dtype=bool)
        self._last_stamp: Optional[float] = None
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
        near = np.abs(sample.foot_pos_odom[:, 2] - self._stand_z) < cfg.contact_height_band_m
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
            drop = self._in_stance & ~raw
            if drop.any() and bounce > 0:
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
                real = estimate_grf_like(sample, est, f_real)
            else:
                real = estimate_grf(sample, state, self.config.grf, force_base=f_real)
            realised_fn, realised_ft = real.normal_n.tolist(), real.tangential_norm_n.tolist()
            if self.config.grf_estimator == "realised":
                est = real
        joint_power = np.abs(sample.tau * sample.dq)
        total = joint_power.sum()
        power = float(total) if math.isfinite(total) or np.all(np.isfinite(joint_power)) else nan
        v_xy = sample.base_lin_vel_odom[:2]
        speed = math.sqrt(v_xy.dot(v_xy))  # np.linalg.norm's own arithmetic for a vector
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
        z = sample.foot_pos_odom[:, 2]
        self._stand_z = np.where(state & np.isfinite(z), z, self._stand_z)
        self._in_stance = state
        return outcomes


def summarize_outcomes(outcomes: Sequence[ContactOutcome]) -> dict[str, Any]:
    """Median and p90 of each indicator over the accepted contacts, and the acceptance rate.

    Only values with positive confidence count. Returns ``{"n_contacts", "n_accepted",
    "acceptance_rate", <indicator>: {"median", "p90", "iqr", "n"}}`` (NaN where none).
    """
    total = len(outcomes)
    accepted = [o for o in outcomes if not o.rejected]
    out: dict[str, Any] = {
        "n_contacts": total,
        "n_accepted": len(accepted),
        "acceptance_rate": (len(accepted) / total) if total else float("nan"),
    }
    y = np.array([o.y for o in accepted]).reshape(-1, 5)
    c = np.array([o.c for o in accepted]).reshape(-1, 5)
    for i, name in enumerate(INDICATORS):
        vals = y[(c[:, i] > 0) & np.isfinite(y[:, i]), i]
        if vals.size:
            q25, q50, q75, q90 = np.percentile(vals, [25, 50, 75, 90])
            out[name] = {"median": float(q50), "p90": float(q90), "iqr": float(q75 - q25), "n": int(vals.size)}
        else:
            out[name] = {"median": float("nan"), "p90": float("nan"), "iqr": float("nan"), "n": 0}
    return out
