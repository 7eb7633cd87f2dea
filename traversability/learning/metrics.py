"""Offline prediction metrics of the paper's Table I (Sec. IV-A) and the retention study.

MAE (physical units), R^2, C80 (empirical coverage, in percent, of the central 80 %
interval of the predictive Student-t induced by the NIG, Eq. paper_evidential_uncertainty),
mean NIG NLL (confidence-weighted, in standardised target units, as the gate's J) and
standardised MAE (MAE divided by the training-target std). Per indicator, only entries
with confidence c > 0 and a finite target count; MAE, R^2 and C80 weigh them equally.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy.special import gammaln

from traversability.contacts.indicators import INDICATORS


def _valid(y: np.ndarray, c: np.ndarray | None) -> np.ndarray:
    ok = np.isfinite(y)
    return ok if c is None else ok & (np.asarray(c) > 0)


def mae(y: np.ndarray, mean: np.ndarray, c: np.ndarray | None = None) -> float:
    """Mean absolute error over the entries with c > 0 (NaN when there are none)."""
    y, mean = np.asarray(y, float), np.asarray(mean, float)
    ok = _valid(y, c)
    return float(np.mean(np.abs(y[ok] - mean[ok]))) if ok.any() else float("nan")


def r2(y: np.ndarray, mean: np.ndarray, c: np.ndarray | None = None) -> float:
    """Coefficient of determination 1 - SS_res / SS_tot (NaN when the targets are constant)."""
    y, mean = np.asarray(y, float), np.asarray(mean, float)
    ok = _valid(y, c)
    if ok.sum() < 2:
        return float("nan")
    ss_tot = np.sum((y[ok] - y[ok].mean()) ** 2)
    return float(1.0 - np.sum((y[ok] - mean[ok]) ** 2) / ss_tot) if ss_tot > 0 else float("nan")


def coverage(
    y: np.ndarray, loc: np.ndarray, scale: np.ndarray, dof: np.ndarray, level: float = 0.8, c: np.ndarray | None = None
) -> float:
    """Percentage of targets inside the central ``level`` Student-t interval."""
    from scipy.stats import t as student_t

    if not 0.0 < level < 1.0:
        raise ValueError(f"coverage level must lie in (0, 1), got {level}")
    y = np.asarray(y, float)
    ok = _valid(y, c)
    if not ok.any():
        return float("nan")
    half = student_t.ppf(0.5 + level / 2.0, np.asarray(dof, float)[ok]) * np.asarray(scale, float)[ok]
    return float(100.0 * np.mean(np.abs(y[ok] - np.asarray(loc, float)[ok]) <= half))


def nig_nll_np(y: np.ndarray, gamma: np.ndarray, nu: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """NumPy twin of :func:`traversability.learning.regressor.nig_nll` (Amini et al. 2020, Eq. 8)."""
    omega = 2.0 * beta * (1.0 + nu)
    return (
        0.5 * np.log(np.pi / nu)
        + 0.5 * np.log(omega)
        + (alpha + 0.5) * np.log1p(nu * (y - gamma) ** 2 / omega)
        + gammaln(alpha)
        - gammaln(alpha + 0.5)
    )


def mean_nll(
    y: np.ndarray, gamma: np.ndarray, nu: np.ndarray, alpha: np.ndarray, beta: np.ndarray, c: np.ndarray | None = None
) -> float:
    """Confidence-weighted mean NIG NLL (units those of ``y``)."""
    y = np.asarray(y, float)
    ok = _valid(y, c)
    if not ok.any():
        return float("nan")
    w = np.ones_like(y) if c is None else np.asarray(c, float)
    nll = nig_nll_np(y[ok], np.asarray(gamma)[ok], np.asarray(nu)[ok], np.asarray(alpha)[ok], np.asarray(beta)[ok])
    return float(np.sum(w[ok] * nll) / np.sum(w[ok]))


def nll_contributions(model, X: np.ndarray, Y: np.ndarray, C: np.ndarray) -> np.ndarray:
    """Each indicator's share of the gate's J (``model.nll``), shape (5,), summing to J.

    Entry h is sum_i c_ih NLL_ih / sum_ih c_ih in standardised target units, so the change of
    J between two models splits exactly into the indicators' changes (what makes a candidate
    fail the anchor test of Eq. paper_promotion_gate). ``model``: a TraversabilityModel.
    """
    Y, C = np.asarray(Y, float), np.asarray(C, float)
    g, nu, a, b = model.predict_standardised(X)
    active = (C > 0) & np.isfinite(Y)
    ys = np.where(active, model.y_scaler.transform(np.where(active, Y, 0.0)), g)
    ell = np.where(active, C * nig_nll_np(ys, g, nu, a, b), 0.0)
    total = float(np.sum(np.where(active, C, 0.0)))
    return ell.sum(axis=0) / total if total > 0 else np.zeros(Y.shape[1])


def standardised_mae(y: np.ndarray, mean: np.ndarray, train_std: float, c: np.ndarray | None = None) -> float:
    """MAE divided by the training-target standard deviation."""
    if not train_std > 0:
        raise ValueError(f"standardised_mae needs a positive training std, got {train_std}")
    return mae(y, mean, c) / float(train_std)


def evaluate(
    prediction,
    Y: np.ndarray,
    C: np.ndarray,
    y_mean: Sequence[float],
    y_std: Sequence[float],
    names: Sequence[str] = INDICATORS,
) -> dict[str, dict[str, float]]:
    """Per-indicator ``{"mae", "r2", "c80", "nll", "smae", "n"}`` for a physical-unit Prediction.

    ``y_mean`` and ``y_std`` are the frozen target scaler's; the NLL is reported in
    standardised units (physical NLL minus log std) so that indicators are comparable.
    """
    Y, C = np.asarray(Y, float), np.asarray(C, float)
    out: dict[str, dict[str, float]] = {}
    for p, name in enumerate(names):
        y, c = Y[:, p], C[:, p]
        s, m = float(y_std[p]), float(y_mean[p])
        # NIG parameters back in standardised units: gamma shifts and scales, beta scales with std^2
        zs = (
            (prediction.gamma[:, p] - m) / s,
            prediction.nu[:, p],
            prediction.alpha[:, p],
            prediction.beta[:, p] / s**2,
        )
        out[name] = {
            "mae": mae(y, prediction.mean[:, p], c),
            "r2": r2(y, prediction.mean[:, p], c),
            "c80": coverage(y, prediction.mean[:, p], prediction.scale[:, p], prediction.dof[:, p], 0.8, c),
            "nll": mean_nll((y - m) / s, *zs, c=c),
            "smae": standardised_mae(y, prediction.mean[:, p], s, c),
            "n": int(_valid(y, c).sum()),
        }
    return out


def reliability_curve(
    prediction,
    Y: np.ndarray,
    C: np.ndarray,
    levels: Sequence[float] = tuple(np.round(np.arange(0.05, 1.0, 0.05), 2)),
) -> dict[str, list[float]]:
    """Empirical coverage (percent) at each nominal level, per indicator (reliability diagram)."""
    Y, C = np.asarray(Y, float), np.asarray(C, float)
    out: dict[str, list[float]] = {"nominal": [100.0 * float(v) for v in levels]}
    for p, name in enumerate(INDICATORS):
        out[name] = [
            coverage(Y[:, p], prediction.mean[:, p], prediction.scale[:, p], prediction.dof[:, p], float(lv), C[:, p])
            for lv in levels
        ]
    return out
