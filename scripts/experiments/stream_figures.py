"""Figures of the stream benchmark (paper, Sec. IV-C).

Fig. 2 plots the relative anchor NLL, 100 (J_anc(deployed) - J_anc(initial)) / |J_anc(initial)|,
of each method's deployed model along the stream: the seed mean as a line, the seed
range as a band, crosses at candidates the anchor gate rejected (at the candidate's
relative anchor NLL), and vertical lines at phase changes. :func:`candidate_figure` shows
the distribution of each candidate's anchor change with rho_max marked.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

_COLOURS = {"clp": "tab:blue", "replay": "tab:orange", "naive": "tab:gray"}
#: display names of the methods (figures and report tables)
METHOD_LABELS = {"clp": "CL-P", "replay": "Replay", "naive": "Naive"}


def anchor_trajectory(run: Mapping[str, Any], n_stream: int) -> np.ndarray:
    """Relative anchor NLL (%) of the deployed model after each stream sample, (n_stream + 1,)."""
    j0 = float(run["anchor_nll_initial"])
    out = np.zeros(n_stream + 1)
    for e in run["events"]:
        out[int(e["n_observed"]) :] = 100.0 * (float(e["J_anc_deployed"]) - j0) / max(abs(j0), 1e-12)
    return out


def anchor_figure(result: Mapping[str, Any], title: str | None = None):
    """Fig. 2 for one stream order (a matplotlib Figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = int(result["n_stream"])
    fig, ax = plt.subplots(figsize=(7.0, 3.6))
    x = np.arange(n + 1)
    methods = list(dict.fromkeys(r["method"] for r in result["runs"]))
    for m in methods:
        runs = [r for r in result["runs"] if r["method"] == m]
        traj = np.stack([anchor_trajectory(r, n) for r in runs])
        col = _COLOURS.get(m, None)
        ax.plot(x, traj.mean(0), color=col, label=f"{METHOD_LABELS.get(m, m)} (mean of {len(runs)} seeds)")
        ax.fill_between(x, traj.min(0), traj.max(0), color=col, alpha=0.2, linewidth=0)
        xs, ys = [], []
        for r in runs:
            j0 = float(r["anchor_nll_initial"])
            for e in r["events"]:
                if e["reason"] == "anchor_degraded":
                    xs.append(e["n_observed"])
                    ys.append(100.0 * (float(e["J_anc_cand"]) - j0) / max(abs(j0), 1e-12))
        if xs:
            ax.scatter(xs, ys, marker="x", color=col, s=18, label=f"{METHOD_LABELS.get(m, m)} gate-rejected candidates")
    for i, ph in enumerate(result["phases"]):
        if i:
            ax.axvline(ph["start"], color="k", linestyle="--", linewidth=0.8)
        ax.text(
            0.5 * (ph["start"] + ph["end"]),
            1.0,
            ph["surface"],
            transform=ax.get_xaxis_transform(),
            ha="center",
            va="bottom",
            fontsize=8,
        )
    ax.axhline(0.0, color="k", linewidth=0.5)
    ax.set_xlabel("stream contacts received")
    ax.set_ylabel("relative anchor NLL of deployed model (%)")
    if title:
        ax.set_title(title, fontsize=9, pad=14)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def candidate_figure(runs: Sequence[Mapping[str, Any]], rho_max: float, methods: Sequence[str] = ("clp", "replay")):
    """Per-candidate relative anchor change 100 (J_anc(cand) - J_anc(cur)) / |J_anc(cur)|, rho_max marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    vals = {
        m: np.array(
            [
                100.0 * (e["J_anc_cand"] - e["J_anc_cur"]) / max(abs(e["J_anc_cur"]), 1e-6)
                for r in runs
                if r["method"] == m
                for e in r["events"]
                if np.isfinite(e["J_anc_cand"])
            ]
        )
        for m in methods
    }
    vals = {m: v for m, v in vals.items() if len(v)}
    lim = max([float(np.max(np.abs(v))) for v in vals.values()] + [100.0 * rho_max * 2])
    bins = np.concatenate([-np.geomspace(lim, 1e-4, 30), np.geomspace(1e-4, lim, 30)])
    for m, v in vals.items():
        ax.hist(
            v,
            bins=bins,
            histtype="step",
            color=_COLOURS.get(m),
            label=f"{METHOD_LABELS.get(m, m)} ({len(v)} candidates)",
        )
    ax.axvline(100.0 * rho_max, color="k", linestyle="--", linewidth=0.9, label=f"rho_max = {100 * rho_max:g} %")
    ax.set_xscale("symlog", linthresh=1e-2)
    ax.set_xlabel("candidate anchor NLL change vs deployed model (%)")
    ax.set_ylabel("candidates")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig
