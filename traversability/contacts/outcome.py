"""One completed foot contact and its five indicators (paper Sec. III-B), from its stance samples.

Each foot is tracked from touchdown ``t_td`` to liftoff ``t_lo``
(:mod:`traversability.contacts.tracker`); at liftoff the contact yields the property vector
(Eq. paper_property_vector)

    y = [d_slip (m), mean F_n (N), r_tr (-), CoT (-), touchdown loading rate (N/s)]

from Eqs. (paper_planar_foot_slip), (paper_mean_normal_grf), (paper_traction_index),
(paper_cost_of_transport) and (paper_touchdown_loading_rate), and the confidences listed
after them. Missing measurements give NaN in ``y`` and zero confidence; a contact whose
smallest confidence is below ``reject_below`` (0.25) is rejected.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional, Sequence

import numpy as np

from traversability.contacts.config import ContactTrackerConfig
from traversability.contacts.grf import check_positive
from traversability.contacts.indicators import INDICATORS
from traversability.contacts.proprio import FOOT_NAMES

#: Go2 mass (kg): the sum of the URDF link masses
GO2_MASS_KG = 15.017
#: tolerance when testing whether a stamp lies in the touchdown window (s)
_WINDOW_TOL_S = 1e-9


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
