"""Report of the stream benchmark: Table II in Markdown and Fig. 2 (paper, Sec. IV-C).

Fig. 2 plots the relative anchor NLL, 100 (J_anc(deployed) - J_anc(initial)) / |J_anc(initial)|,
of each method's deployed model along the stream: the seed mean as a line, the seed
range as a band, crosses at candidates the anchor gate rejected (at the candidate's
relative anchor NLL), and vertical lines at phase changes.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from scripts.experiments.stream_study import PAPER_TABLE_II

_COLOURS = {"clp": "tab:blue", "replay": "tab:orange", "naive": "tab:gray"}
_LABELS = {"clp": "CL-P", "replay": "Replay", "naive": "Naive"}


def anchor_trajectory(run: Mapping[str, Any], n_stream: int) -> np.ndarray:
    """Relative anchor NLL (%) of the deployed model after each stream sample, (n_stream + 1,)."""
    j0 = float(run["anchor_nll_initial"])
    out = np.zeros(n_stream + 1)
    for e in run["events"]:
        out[int(e["n_observed"]):] = 100.0 * (float(e["J_anc_deployed"]) - j0) / max(abs(j0), 1e-12)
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
        ax.plot(x, traj.mean(0), color=col, label=f"{_LABELS.get(m, m)} (mean of {len(runs)} seeds)")
        ax.fill_between(x, traj.min(0), traj.max(0), color=col, alpha=0.2, linewidth=0)
        xs, ys = [], []
        for r in runs:
            j0 = float(r["anchor_nll_initial"])
            for e in r["events"]:
                if e["reason"] == "anchor_degraded":
                    xs.append(e["n_observed"])
                    ys.append(100.0 * (float(e["J_anc_cand"]) - j0) / max(abs(j0), 1e-12))
        if xs:
            ax.scatter(xs, ys, marker="x", color=col, s=18, label=f"{_LABELS.get(m, m)} gate-rejected candidates")
    for i, ph in enumerate(result["phases"]):
        if i:
            ax.axvline(ph["start"], color="k", linestyle="--", linewidth=0.8)
        ax.text(0.5 * (ph["start"] + ph["end"]), 1.0, ph["surface"], transform=ax.get_xaxis_transform(),
                ha="center", va="bottom", fontsize=8)
    ax.axhline(0.0, color="k", linewidth=0.5)
    ax.set_xlabel("stream contacts received")
    ax.set_ylabel("relative anchor NLL of deployed model (%)")
    if title:
        ax.set_title(title, fontsize=9, pad=14)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def _f(v: Any, digits: int = 3) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return "n/a" if v is None or not np.isfinite(v) else f"{float(v):.{digits}f}"


def table_ii(summary: Mapping[str, Mapping[str, Any]], methods: Sequence[str]) -> list[str]:
    """Markdown rows: ours (seed mean [min, max]) beside the paper's figures."""
    lines = ["| Method | Adapt. % (up) | Lab % (down) | Anchor NLL % (down) | Final macro sMAE (down) | promoted | "
             "gate-rejected | recent-rejected | opportunities |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for m in methods:
        s = summary[m]
        cells = [f"{_f(s[k], 5 if k == 'final_macro_mae' else 3)} [{_f(s[k + '_min'])}, {_f(s[k + '_max'])}]"
                 for k in ("adapt_pct", "lab_pct", "anchor_nll_pct", "final_macro_mae")]
        lines.append(f"| {_LABELS.get(m, m)} (ours) | " + " | ".join(cells) +
                     f" | {s['promoted']} | {s['gate_rejected']} | {s['recent_rejected']} | {s['opportunities']} |")
    for m, p in PAPER_TABLE_II.items():
        lines.append(f"| {_LABELS[m]} (paper, hardware) | {p['adapt_pct']:.3f} | {p['lab_pct']:.3f} | "
                     f"{p['anchor_nll_pct']:.3f} | {p['final_macro_mae']:.5f} | {p['promoted']} | "
                     f"{p['gate_rejected']} | {p['recent_rejected']} | 80 |")
    return lines


def target_check(summary: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """The issue's target: CL-P anchor NLL degradation >= 23.1 % lower than Replay's, adaptation >= 95 %."""
    if "clp" not in summary or "replay" not in summary:
        return {}
    c, r = summary["clp"], summary["replay"]
    red = 100.0 * (r["anchor_nll_pct"] - c["anchor_nll_pct"]) / abs(r["anchor_nll_pct"]) \
        if r["anchor_nll_pct"] != 0 else float("nan")
    ratio = c["adapt_pct"] / r["adapt_pct"] if r["adapt_pct"] != 0 else float("nan")
    return {"anchor_reduction_pct": red, "adapt_ratio": ratio,
            "meets_anchor_target": bool(np.isfinite(red) and red >= 23.1),
            "meets_adapt_target": bool(np.isfinite(ratio) and ratio >= 0.95)}


def report_markdown(results: Sequence[Mapping[str, Any]], header: Mapping[str, Any], figures: Sequence[str]) -> str:
    """The whole report: one Table II per stream order, the target check and the figures."""
    out = ["# Continual acquisition and retention (paper Sec. IV-C, Table II)", ""]
    out += [f"- {k}: {v}" for k, v in header.items()]
    out += ["", "Figures are seed means with [min, max] over seeds; candidate counts are totals over seeds. "
            "Adaptation is the mean % reduction of a new surface's test sMAE over its phase; Lab and anchor "
            "NLL are % changes from the initial to the final deployed model. The paper's numbers come from "
            "its hardware stream (951 contacts), ours from the stream named above.", ""]
    for res, fig in zip(results, figures):
        methods = list(res["summary"])
        out += [f"## Stream order: {' -> '.join(res['order'])} ({res['n_stream']} contacts)", ""]
        out += table_ii(res["summary"], methods)
        chk = target_check(res["summary"])
        if chk:
            out += ["", f"Target (CL-P anchor NLL degradation >= 23.1 % lower than Replay's, adaptation >= 95 % of "
                    f"Replay's): reduction {_f(chk['anchor_reduction_pct'], 1)} % "
                    f"({'met' if chk['meets_anchor_target'] else 'not met'}), adaptation ratio "
                    f"{_f(chk['adapt_ratio'], 3)} ({'met' if chk['meets_adapt_target'] else 'not met'})."]
        out += ["", "Per-surface adaptation % (seed means):", ""]
        surfaces = res["order"]
        out += ["| Method | " + " | ".join(surfaces) + " |", "|" + " --- |" * (len(surfaces) + 1)]
        for m in methods:
            rs = [r for r in res["runs"] if r["method"] == m]
            out.append(f"| {_LABELS.get(m, m)} | " + " | ".join(
                _f(np.mean([r["adapt_per_surface_pct"][s] for r in rs])) for s in surfaces) + " |")
        out += ["", f"![Fig. 2]({fig})", ""]
    return "\n".join(out) + "\n"
