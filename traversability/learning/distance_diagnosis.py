"""Prediction error and epistemic variance against view distance (issue 21, part 1).

Texture descriptors change with the distance a patch is seen from; a model trained on views
at every distance (``collect --views``) may still predict distant patches worse and, worse
still, without saying so through its epistemic variance. This module bins the test split by
each sample's view distance (the planar camera-to-patch distance recorded with the sample,
:class:`traversability.learning.dataset.SampleSet`) in bins of ``bin_m`` (0.5 m) and reports,
per bin, per surface and over all surfaces, for every indicator:

* ``mae``: mean absolute error of the predictive mean, over samples whose confidence is > 0
  (every sample counts equally, as in Table I's MAE);
* ``epistemic_var``: the mean epistemic variance ``beta / (nu (alpha - 1))`` in standardised
  target units (divided by the target scaler's variance, so indicators compare).

A bin is *populated* when it holds at least ``min_count`` (20) samples with confidence > 0;
``far_to_near_mae`` is the MAE in the farthest populated bin over that in the nearest, for each
indicator (the issue's check: <= 1.5 for the planar slip).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from traversability.contacts.indicators import INDICATORS

BIN_M = 0.5
MIN_COUNT = 20


def _nan_to_none(v: float) -> float | None:
    return None if not math.isfinite(v) else float(v)


def distance_diagnosis(
    prediction,
    Y: np.ndarray,
    C: np.ndarray,
    distance_m: np.ndarray,
    surface: np.ndarray,
    y_std: Sequence[float],
    bin_m: float = BIN_M,
    min_count: int = MIN_COUNT,
    names: Sequence[str] = INDICATORS,
) -> dict:
    """The per-bin table as a JSON-ready dict (see the module docstring); ``{"available": False}``
    when no sample has a finite view distance (shards written before it was recorded)."""
    Y, C = np.asarray(Y, float), np.asarray(C, float)
    d = np.asarray(distance_m, float)
    surface = np.asarray(surface).astype(str)
    known = np.isfinite(d)
    if not known.any():
        return {"available": False, "reason": "no sample of the test split records its view distance"}
    n_bins = int(math.floor(d[known].max() / bin_m)) + 1
    b = np.where(known, np.floor(np.where(known, d, 0.0) / bin_m), -1).astype(int)
    groups = {"all": np.ones(len(d), bool)} | {s: surface == s for s in sorted(set(surface.tolist()))}
    out: dict = {
        "available": True,
        "bin_m": bin_m,
        "min_count": min_count,
        "bins_lo_m": [round(k * bin_m, 6) for k in range(n_bins)],
        "unknown_distance": int((~known).sum()),
        "groups": {},
    }
    err = np.abs(np.asarray(prediction.mean, float) - Y)
    var = np.asarray(prediction.var_epistemic, float) / np.asarray(y_std, float) ** 2
    for g, mask in groups.items():
        rows: dict = {"count": [int(((b == k) & mask).sum()) for k in range(n_bins)]}
        for p, name in enumerate(names):
            ok = C[:, p] > 0
            n, mae, ev = [], [], []
            for k in range(n_bins):
                sel = (b == k) & mask & ok
                n.append(int(sel.sum()))
                mae.append(_nan_to_none(float(err[sel, p].mean())) if sel.any() else None)
                ev.append(_nan_to_none(float(var[sel, p].mean())) if sel.any() else None)
            populated = [k for k in range(n_bins) if n[k] >= min_count]
            ratio = None
            if len(populated) >= 2 and mae[populated[0]]:
                ratio = mae[populated[-1]] / mae[populated[0]]
            rows[name] = {
                "n": n,
                "mae": mae,
                "epistemic_var": ev,
                "nearest_populated_bin": populated[0] if populated else None,
                "farthest_populated_bin": populated[-1] if populated else None,
                "far_to_near_mae": ratio,
            }
        out["groups"][g] = rows
    return out


def distance_figure(diag: dict, names: Sequence[str] = ("planar_slip_m", "traction_index")):
    """Figure: test MAE (top row) and mean epistemic variance (bottom row) per distance bin, one
    column per indicator, one line per surface and over all surfaces (populated bins drawn solid)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(names), figsize=(4.2 * len(names), 6.4), squeeze=False)
    if not diag.get("available"):
        for ax in axes.ravel():
            ax.text(0.5, 0.5, diag.get("reason", "no view distances"), ha="center", va="center", fontsize=8)
            ax.set_axis_off()
        return fig
    w = diag["bin_m"]
    centres = np.asarray(diag["bins_lo_m"]) + w / 2
    for j, name in enumerate(names):
        for g, rows in diag["groups"].items():
            r = rows[name]
            for i, key in enumerate(("mae", "epistemic_var")):
                v = np.array([np.nan if x is None else x for x in r[key]], float)
                full = np.where(np.asarray(r["n"]) >= diag["min_count"], v, np.nan)
                style = {"lw": 2.0, "color": "k"} if g == "all" else {"lw": 1.2}
                (line,) = axes[i, j].plot(centres, full, marker="o", ms=3, label=g, **style)
                axes[i, j].plot(centres, v, ls=":", lw=0.8, color=line.get_color())
        axes[0, j].set(title=name, ylabel="test MAE")
        axes[1, j].set(xlabel="view distance (m)", ylabel="mean epistemic var (std. units)")
        axes[1, j].set_yscale("log")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Test split by view distance ({w} m bins; dotted: < {diag['min_count']} samples)", fontsize=9)
    fig.tight_layout()
    return fig
