"""Confidence intervals of the stream benchmark's figures (paper Sec. IV-C, Table II).

Paired bootstrap over contacts: each resample draws, with replacement, the contacts of
every test set and of the anchor once, and the *same* draw is applied to every method,
seed, stream order and to both ends of each relative change (before/after a phase, initial/
final model). The statistic of a resample is the seed (and order) mean of the metric, so
the interval reflects how much Table II would move with other test and anchor contacts
from the same walks; optimiser seeds are averaged, not resampled.

The gate's promotion rate is the one Table II figure that a resample of contacts cannot
move: that would need the learners rerun. :func:`promotion_ci` therefore resamples whole
runs: each (seed, stream order) run of a method is one cluster of update opportunities, and
the statistic is the pooled rate, total promoted / total opportunities (the paper's 53 of 80).
With 15 runs (5 seeds x 3 orders) the interval says how far the rate would move with other
optimiser seeds and orders; with one run there is nothing to resample and it has zero width.

Also here: each stream phase's target shift in units of the floor's std (what makes a
stream harsh or gentle), Eq.-free bookkeeping for the report.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from traversability.contacts.indicators import INDICATORS


def contact_errors(model, test, indicators: Sequence[str]) -> np.ndarray:
    """(n, P) |y - mean| / training std per contact and indicator; NaN where c <= 0 or y is not finite."""
    mean = model.predict(test.X).mean
    cols = [INDICATORS.index(n) for n in indicators]
    Y, C = np.asarray(test.Y, float)[:, cols], np.asarray(test.C, float)[:, cols]
    err = np.abs(Y - mean[:, cols]) / np.asarray(model.y_scaler.std, float)[cols]
    return np.where((C > 0) & np.isfinite(Y), err, np.nan)


def anchor_terms(model, X, Y, C) -> tuple[np.ndarray, np.ndarray]:
    """Per-contact numerator and weight of the confidence-weighted NIG NLL: J = sum(num) / sum(den)."""
    import torch

    from traversability.learning.regressor import nig_nll

    C = np.asarray(C, np.float64)
    g, nu, a, b = (torch.from_numpy(np.asarray(v, np.float64)) for v in model.predict_standardised(X))
    ys = torch.from_numpy(np.where(C > 0, model.y_scaler.transform(np.asarray(Y, np.float64)), 0.0))
    active = torch.from_numpy(C > 0)
    ell = nig_nll(torch.where(active, ys, g), g, nu, a, b).numpy()
    w = np.where(C > 0, C, 0.0)
    return (w * np.where(C > 0, ell, 0.0)).sum(1), w.sum(1)


def _weights(n: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot + 1, n) resample counts; row 0 is the original sample (all ones)."""
    return np.vstack([np.ones((1, n)), rng.multinomial(n, np.full(n, 1.0 / n), size=n_boot)])


def _smae(err: np.ndarray, W: np.ndarray) -> np.ndarray:
    ok = np.isfinite(err)
    with np.errstate(invalid="ignore", divide="ignore"):
        per = (W @ np.where(ok, err, 0.0)) / (W @ ok.astype(float))
    return np.nanmean(per, axis=1)


def _pct(before: np.ndarray, after: np.ndarray) -> np.ndarray:
    return 100.0 * (after - before) / np.maximum(np.abs(before), 1e-12)


def _ci(values: np.ndarray, level: float) -> dict[str, float]:
    lo, hi = np.nanpercentile(values[1:], [50 * (1 - level), 50 * (1 + level)])
    return {"mean": float(values[0]), "lo": float(lo), "hi": float(hi)}


def bootstrap_table(
    runs: Sequence[Mapping[str, Any]], methods: Sequence[str], n_boot: int = 1000, seed: int = 0, level: float = 0.95
) -> dict[str, Any]:
    """Paired-bootstrap CIs of Adapt, Lab and Anchor per method, and of CL-P - Replay on the anchor.

    Each run needs ``contacts`` as written by :func:`scripts.experiments.stream_study.run_one`:
    ``adapt`` {surface: (err_before, err_after)}, ``lab`` {surface: (err_initial, err_final)},
    ``anchor`` ((num_initial, den_initial), (num_final, den_final)).
    Returns ``{method: {"adapt_pct"|"lab_pct"|"anchor_nll_pct": {"mean", "lo", "hi"}, "promoted_fraction":
    {"mean", "lo", "hi", "n_runs"}}, "clp_minus_replay": {...}, "anchor_reduction_pct": {...}, "adapt_ratio":
    {...}, "n_boot", "level"}`` (the CL-P - Replay keys only with both methods; ``promoted_fraction`` is
    :func:`promotion_ci`, over runs, and only where the method had opportunities).
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    rng = np.random.default_rng(seed)
    first = runs[0]["contacts"]
    surfaces = sorted(set(first["adapt"]) | set(first["lab"]))
    W = {}
    for s in surfaces:
        n = len((first["adapt"].get(s) or first["lab"].get(s))[0])
        W[s] = _weights(n, n_boot, rng)
    Wa = _weights(len(first["anchor"][0][0]), n_boot, rng)
    per_method: dict[str, dict[str, np.ndarray]] = {}
    for m in methods:
        rs = [r["contacts"] for r in runs if r["method"] == m]
        if not rs:
            continue
        adapt = np.mean(
            [np.mean([-_pct(_smae(b, W[s]), _smae(a, W[s])) for s, (b, a) in c["adapt"].items()], 0) for c in rs], 0
        )
        lab = np.mean(
            [
                np.mean([_pct(_smae(b, W[s]), _smae(a, W[s])) for s, (b, a) in c["lab"].items()], 0)
                if c["lab"]
                else np.full(n_boot + 1, np.nan)
                for c in rs
            ],
            0,
        )
        anc = np.mean(
            [
                _pct(
                    (Wa @ c["anchor"][0][0]) / (Wa @ c["anchor"][0][1]),
                    (Wa @ c["anchor"][1][0]) / (Wa @ c["anchor"][1][1]),
                )
                for c in rs
            ],
            0,
        )
        per_method[m] = {"adapt_pct": adapt, "lab_pct": lab, "anchor_nll_pct": anc}
    out: dict[str, Any] = {m: {k: _ci(v, level) for k, v in d.items()} for m, d in per_method.items()}
    for m in out:  # the gate's rate: over runs, not contacts (promotion_ci)
        rate = promotion_ci(runs, m, n_boot=n_boot, seed=seed, level=level)
        if rate is not None:
            out[m]["promoted_fraction"] = rate
    if "clp" in per_method and "replay" in per_method:
        c, r = per_method["clp"]["anchor_nll_pct"], per_method["replay"]["anchor_nll_pct"]
        out["clp_minus_replay"] = _ci(c - r, level)
        with np.errstate(invalid="ignore", divide="ignore"):
            out["anchor_reduction_pct"] = _ci(100.0 * (r - c) / np.abs(r), level)
            out["adapt_ratio"] = _ci(per_method["clp"]["adapt_pct"] / per_method["replay"]["adapt_pct"], level)
    out.update(n_boot=int(n_boot), level=float(level))
    return out


def promotion_ci(
    runs: Sequence[Mapping[str, Any]], method: str = "clp", n_boot: int = 1000, seed: int = 0, level: float = 0.95
) -> dict[str, float] | None:
    """Cluster-bootstrap CI of a method's pooled promotion rate, total promoted / total opportunities.

    ``runs`` are the study's run records (``method``, ``promoted``, ``opportunities``; ``runs.json``
    holds them too), one per seed and stream order. Each resample draws the method's runs with
    replacement. Returns ``{"mean", "lo", "hi", "n_runs"}`` (rates in [0, 1]), or None when the
    method has no run or no opportunity.
    """
    if n_boot < 1:
        raise ValueError(f"n_boot must be >= 1, got {n_boot}")
    rs = [r for r in runs if r["method"] == method]
    promoted = np.array([r["promoted"] for r in rs], dtype=np.float64)
    opportunities = np.array([r["opportunities"] for r in rs], dtype=np.float64)
    if not rs or opportunities.sum() <= 0:
        return None
    W = _weights(len(rs), n_boot, np.random.default_rng(seed))
    with np.errstate(invalid="ignore", divide="ignore"):
        rate = (W @ promoted) / (W @ opportunities)
    return {**_ci(rate, level), "n_runs": len(rs)}


def target_shift(
    floor_set, phase_sets: Mapping[str, Any], indicators: Sequence[str] = ("planar_slip_m", "traction_index")
) -> dict[str, dict[str, float]]:
    """Per phase surface: (mean target on the phase - floor mean) / floor std, per indicator (c > 0 only)."""

    def stats(s, p):
        y, c = np.asarray(s.Y, float)[:, p], np.asarray(s.C, float)[:, p]
        ok = (c > 0) & np.isfinite(y)
        return y[ok]

    out: dict[str, dict[str, float]] = {}
    for name, s in phase_sets.items():
        row = {}
        for ind in indicators:
            p = INDICATORS.index(ind)
            f, v = stats(floor_set, p), stats(s, p)
            sd = float(np.std(f))
            row[ind] = float((np.mean(v) - np.mean(f)) / sd) if len(v) and len(f) and sd > 0 else float("nan")
        out[name] = row
    return out
