"""Report of the stream benchmark: Table II in Markdown and Fig. 2 (paper, Sec. IV-C).

The figures (Fig. 2 and the per-candidate anchor change) are in
:mod:`scripts.experiments.stream_figures`.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from scripts.experiments.stream_figures import METHOD_LABELS as _LABELS
from scripts.experiments.stream_study import PAPER_TABLE_II


def _f(v: Any, digits: int = 3) -> str:
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return "n/a" if v is None or not np.isfinite(v) else f"{float(v):.{digits}f}"


def table_ii(summary: Mapping[str, Mapping[str, Any]], methods: Sequence[str]) -> list[str]:
    """Markdown rows: ours (seed mean [min, max]) beside the paper's figures."""
    lines = [
        "| Method | Adapt. % (up) | Lab % (down) | Anchor NLL % (down) | Final macro sMAE (down) | promoted | "
        "gate-rejected | recent-rejected | opportunities |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m in methods:
        s = summary[m]
        cells = [
            f"{_f(s[k], 5 if k == 'final_macro_mae' else 3)} [{_f(s[k + '_min'])}, {_f(s[k + '_max'])}]"
            for k in ("adapt_pct", "lab_pct", "anchor_nll_pct", "final_macro_mae")
        ]
        lines.append(
            f"| {_LABELS.get(m, m)} (ours) | "
            + " | ".join(cells)
            + f" | {s['promoted']} | {s['gate_rejected']} | {s['recent_rejected']} | {s['opportunities']} |"
        )
    for m, p in PAPER_TABLE_II.items():
        lines.append(
            f"| {_LABELS[m]} (paper, hardware) | {p['adapt_pct']:.3f} | {p['lab_pct']:.3f} | "
            f"{p['anchor_nll_pct']:.3f} | {p['final_macro_mae']:.5f} | {p['promoted']} | "
            f"{p['gate_rejected']} | {p['recent_rejected']} | 80 |"
        )
    return lines


def target_check(summary: Mapping[str, Mapping[str, Any]], ci: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The targets: CL-P anchor NLL degradation >= 23.1 % lower than Replay's with the paired CI of
    CL-P - Replay excluding 0, adaptation >= 90 % of Replay's, CL-P promoting 25-90 % of its opportunities."""
    if "clp" not in summary or "replay" not in summary:
        return {}
    c, r = summary["clp"], summary["replay"]
    red = (
        100.0 * (r["anchor_nll_pct"] - c["anchor_nll_pct"]) / abs(r["anchor_nll_pct"])
        if r["anchor_nll_pct"] != 0
        else float("nan")
    )
    ratio = c["adapt_pct"] / r["adapt_pct"] if r["adapt_pct"] != 0 else float("nan")
    frac = c["promoted"] / c["opportunities"] if c.get("opportunities") else float("nan")
    out = {
        "anchor_reduction_pct": red,
        "adapt_ratio": ratio,
        "clp_promoted_fraction": frac,
        "meets_anchor_target": bool(np.isfinite(red) and red >= 23.1),
        "meets_adapt_target": bool(np.isfinite(ratio) and ratio >= 0.90),
        "meets_promotion_target": bool(np.isfinite(frac) and 0.25 <= frac <= 0.90),
    }
    if ci is not None and "clp_minus_replay" in ci:
        d = ci["clp_minus_replay"]
        out["difference_ci_excludes_0"] = bool(d["hi"] < 0 or d["lo"] > 0)
    return out


def promotion_interval(rate: Mapping[str, float] | None, digits: int = 1) -> str:
    """``"[20.1, 26.9]"``: the CI over runs of a promotion rate (stream_stats.promotion_ci), in %."""
    return "n/a" if rate is None else f"[{_f(100 * rate['lo'], digits)}, {_f(100 * rate['hi'], digits)}]"


def promotion_cell(rate: Mapping[str, float] | None, digits: int = 1) -> str:
    """``"23.4 [20.1, 26.9]"``: a promotion rate and its CI over runs, in %."""
    return "n/a" if rate is None else f"{_f(100 * rate['mean'], digits)} {promotion_interval(rate, digits)}"


def ci_table(ci: Mapping[str, Any], methods: Sequence[str]) -> list[str]:
    """Markdown rows: seed-mean figure with its paired-bootstrap CI per method, then CL-P - Replay."""
    cell = lambda d: f"{_f(d['mean'])} [{_f(d['lo'])}, {_f(d['hi'])}]"
    level = int(round(100 * ci.get("level", 0.95)))
    lines = [
        f"| Method | Adapt. % ({level} % CI) | Lab % ({level} % CI) | Anchor NLL % ({level} % CI) | "
        f"promoted % ({level} % CI over runs) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for m in methods:
        if m in ci:
            lines.append(
                f"| {_LABELS.get(m, m)} | "
                + " | ".join(cell(ci[m][k]) for k in ("adapt_pct", "lab_pct", "anchor_nll_pct"))
                + f" | {promotion_cell(ci[m].get('promoted_fraction'))} |"
            )
    if "clp_minus_replay" in ci:
        lines += [
            "",
            f"CL-P - Replay anchor NLL degradation: {cell(ci['clp_minus_replay'])} percentage points; "
            f"relative reduction {cell(ci['anchor_reduction_pct'])} %; adaptation ratio CL-P / Replay "
            f"{cell(ci['adapt_ratio'])} (paired bootstrap over contacts, {ci['n_boot']} resamples).",
        ]
    return lines


def optimizer_section(cal: Mapping[str, Any]) -> list[str]:
    """The optimiser rule's table (lr_calibration.optimizer_table), recomputed on this run's floor data."""
    table = cal.get("optimizer_table") or []
    if not table:
        return []
    out = [
        "",
        "### Candidate optimiser (sensitivity table of the optimiser rule; floor data only)",
        "",
        "Synthetic new surface: the floor fit block with every descriptor moved by one floor std per dimension "
        "(fixed random signs) and every target by one floor std. Gain: median relative change of J on the "
        "equally shifted selection split; floor change: on the unshifted selection split. `cal`: the "
        "null-candidate lr; `floor`: the floor-matched lr (largest lr whose candidates, with those of every "
        "smaller lr, keep the median floor change <= rho_max). Rule: the optimiser with the most negative gain "
        f"at its floor-matched lr. Rule's choice on this run's floor data: **{cal.get('optimizer_rule_choice')}**; "
        f"configured: **{cal.get('optimizer')}**.",
        "",
        "| optimiser | lr | null change | null abs. change | gain | floor change |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    mark = lambda r: "".join(t for t, k in ((" cal", "calibrated"), (" floor", "floor_matched")) if r[k])
    out += [
        f"| {r['optimizer']} | {r['lr']:g}{mark(r)} | {r['null_median_change']:.5f} | "
        f"{r['null_median_abs_change']:.5f} | {_f(r['informative_median_gain'], 4)} | "
        f"{_f(r['informative_median_floor_change'], 5)} |"
        for r in table
    ]
    return out


def candidate_kind_section(methods: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The gate's decisions split by candidate kind (steps / refit), when refits ran."""
    rows = [(m, kind, c) for m, row in methods.items() for kind, c in (row.get("by_candidate") or {}).items()]
    if not rows:
        return []
    out = [
        "",
        '## Candidates by kind (`continual.refit_every`; README "Refit candidates in the stream study")',
        "",
        "| method | candidate | promoted / opportunities |",
        "| --- | --- | --- |",
    ]
    return out + [f"| {_LABELS.get(m, m)} | {kind} | {c['promoted']} / {c['opportunities']} |" for m, kind, c in rows]


def study_sections(summary: Mapping[str, Any], candidate_png: str) -> list[str]:
    """Report sections beyond Table II: calibration, target shift, pooled CIs, candidates, sensitivity."""
    cal = summary["calibration"]
    out = ["## Candidate learning rate", ""]
    if cal["overridden_by_lr_flag"] is not None:
        out.append(f"`--lr {cal['overridden_by_lr_flag']:g}` given: the calibration was not run.")
    else:
        out += [
            f"Calibrated before the stream on the floor fit / model-selection split only: {cal['k']} null "
            f"candidates per lr (the real protocol, optimiser **{cal.get('optimizer')}**, on floor data the model "
            f"was fitted on); chosen: the largest lr that, with every smaller lr of the grid, keeps the median "
            f"signed relative change of J on the selection split <= rho_max = {cal['rho_max']} (the anchor test "
            f"is one-sided; |change| is shown for reference). Chosen lr: **{cal['chosen_lr']:g}**.",
            "",
            "| lr | median null-candidate change of J | median abs. change |",
            "| --- | --- | --- |",
        ]
        absolute = cal.get("per_lr_median_abs_change") or {}
        out += [
            f"| {float(k):g} | {v:.5f} | {_f(absolute.get(k), 5)} |" for k, v in cal["per_lr_median_change"].items()
        ]
    out += optimizer_section(cal)
    shift = summary["target_shift_floor_std"]
    inds = list(next(iter(shift.values()))) if shift else []
    out += [
        "",
        "## Target shift of each phase (floor-std units)",
        "",
        "(mean target on the phase's stream contacts - floor mean) / floor std, floor = the initial walk.",
        "",
        "| phase | " + " | ".join(inds) + " |",
        "|" + " --- |" * (len(inds) + 1),
    ]
    out += [f"| {s} | " + " | ".join(_f(v[i], 2) for i in inds) + " |" for s, v in shift.items()]
    pooled = summary["all_orders"]
    n_orders = len(summary["orders"])
    out += ["", f"## Over all {n_orders} order(s) and {len(summary['seeds'])} seed(s), with 95 % CIs", ""]
    out += ci_table(pooled["ci"], list(pooled["methods"]))
    t = pooled["target"]
    if t:
        out += [
            "",
            f"CL-P promoted {pooled['methods']['clp']['promoted']} of {pooled['methods']['clp']['opportunities']}"
            f" opportunities ({_f(100 * t['clp_promoted_fraction'], 1)} %, 95 % CI over runs "
            f"{promotion_interval(pooled['ci'].get('clp', {}).get('promoted_fraction'))}; target 25-90 %); "
            f"anchor reduction {_f(t['anchor_reduction_pct'], 1)} % (target >= 23.1 %, "
            "CI of the difference excludes 0: "
            f"{t.get('difference_ci_excludes_0')}); adaptation ratio {_f(t['adapt_ratio'], 3)} (target >= 0.90).",
        ]
    out += candidate_kind_section(pooled["methods"])
    out += ["", f"![per-candidate anchor change]({candidate_png})", ""]
    if summary.get("sensitivity"):
        out += [
            f"## Sensitivity to the candidate lr (first order, seeds {summary.get('sensitivity_seeds')}; "
            "not used to choose the headline)",
            "",
            "| lr | method | promoted | gate-rejected | opportunities | Adapt. % | Lab % | Anchor NLL % |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        out += [
            f"| {r['lr']:g} | {_LABELS.get(r['method'], r['method'])} | {r['promoted']} | {r['gate_rejected']} | "
            f"{r['opportunities']} | {_f(r['adapt_pct'])} | {_f(r['lab_pct'])} | {_f(r['anchor_nll_pct'])} |"
            for r in summary["sensitivity"]
        ]
    return out


def report_markdown(
    results: Sequence[Mapping[str, Any]], header: Mapping[str, Any], figures: Sequence[str], extra: Sequence[str] = ()
) -> str:
    """The whole report: one Table II per stream order, the target check and the figures."""
    out = ["# Continual acquisition and retention (paper Sec. IV-C, Table II)", ""]
    out += [f"- {k}: {v}" for k, v in header.items()]
    out += [
        "",
        "Figures are seed means with [min, max] over seeds; candidate counts are totals over seeds. "
        "Adaptation is the mean % reduction of a new surface's test sMAE over its phase; Lab and anchor "
        "NLL are % changes from the initial to the final deployed model. The paper's numbers come from "
        "its hardware stream (951 contacts), ours from the stream named above.",
        "",
    ]
    for res, fig in zip(results, figures):
        methods = list(res["summary"])
        out += [f"## Stream order: {' -> '.join(res['order'])} ({res['n_stream']} contacts)", ""]
        out += table_ii(res["summary"], methods)
        if "ci" in res:
            out += [""] + ci_table(res["ci"], methods)
        chk = target_check(res["summary"])
        if chk:
            out += [
                "",
                f"Target (CL-P anchor NLL degradation >= 23.1 % lower than Replay's, adaptation >= 90 % of "
                f"Replay's): reduction {_f(chk['anchor_reduction_pct'], 1)} % "
                f"({'met' if chk['meets_anchor_target'] else 'not met'}), adaptation ratio "
                f"{_f(chk['adapt_ratio'], 3)} ({'met' if chk['meets_adapt_target'] else 'not met'}).",
            ]
        out += ["", "Per-surface adaptation % (seed means):", ""]
        surfaces = res["order"]
        out += ["| Method | " + " | ".join(surfaces) + " |", "|" + " --- |" * (len(surfaces) + 1)]
        for m in methods:
            rs = [r for r in res["runs"] if r["method"] == m]
            out.append(
                f"| {_LABELS.get(m, m)} | "
                + " | ".join(_f(np.mean([r["adapt_per_surface_pct"][s] for r in rs])) for s in surfaces)
                + " |"
            )
        out += ["", f"![Fig. 2]({fig})", ""]
    out += list(extra)
    return "\n".join(out) + "\n"
