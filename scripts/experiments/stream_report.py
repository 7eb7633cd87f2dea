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


def readme_table(summaries: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """README Table II from finished runs' summary.json (``{label: summary}``): pooled over all
    orders and seeds, 95 % CIs, candidate counts, the optimiser, the lr and the targets."""
    out = [
        "| stream | method | Adapt. % | Lab % | Anchor NLL % | promoted / opportunities |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    cell = lambda d: f"{_f(d['mean'], 2)} [{_f(d['lo'], 2)}, {_f(d['hi'], 2)}]"
    notes = []
    for label, s in summaries.items():
        pooled, ci = s["all_orders"]["methods"], s["all_orders"]["ci"]
        for m, row in pooled.items():
            out.append(
                f"| `{label}` | {_LABELS.get(m, m)} | "
                + " | ".join(cell(ci[m][k]) for k in ("adapt_pct", "lab_pct", "anchor_nll_pct"))
                + f" | {row['promoted']} / {row['opportunities']} |"
            )
        cal, t, d = s["calibration"], s["all_orders"]["target"], ci.get("clp_minus_replay")
        notes.append(
            f"- `{label}`: {len(s['seeds'])} seeds x {len(s['orders'])} order(s), anchor {s['n_anchor']} contacts, "
            f"stream {s['n_stream']}; candidate optimiser {cal.get('optimizer')}, lr {cal['lr_used']:g}; "
            f"study wall time {s['wall_s']:.0f} s."
            + (
                f" CL-P promoted {_f(100 * t['clp_promoted_fraction'], 1)} % (95 % CI over runs "
                f"{promotion_interval(ci.get('clp', {}).get('promoted_fraction'))}); anchor reduction vs Replay "
                f"{_f(t['anchor_reduction_pct'], 1)} % (CL-P - Replay {cell(d)} points); adaptation ratio "
                f"{_f(t['adapt_ratio'], 3)}. {target_verdicts(t, ci)}"
                if t and d
                else ""
            )
        )
    return out + [""] + notes


def target_verdicts(target: Mapping[str, Any], ci: Mapping[str, Any]) -> str:
    """Issue 15's four targets, met or not, in one sentence (``target`` as :func:`target_check` returns it)."""
    word = lambda ok: "met" if ok else "**not met**"
    anchor = target["meets_anchor_target"] and target.get("difference_ci_excludes_0", False)
    lab = ci.get("replay", {}).get("lab_pct", {}).get("mean")
    return (
        f"Targets: CL-P promotes 25-90 %: {word(target['meets_promotion_target'])}; anchor degradation >= 23.1 % "
        f"below Replay's with the CI of the difference excluding 0: {word(anchor)}; adaptation >= 90 % of "
        f"Replay's: {word(target['meets_adapt_target'])}; Replay's Lab <= 10 %: "
        f"{word(lab is not None and np.isfinite(lab) and lab <= 10.0)}."
    )


def kind_table(summaries: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """README "Candidates by kind": per stream, promoted / opportunities of each method's refit and step
    candidates, pooled over all orders and seeds (``methods.*.by_candidate``); [] when no run refitted."""
    cols = [(m, kind) for m in ("clp", "replay") for kind in ("refit", "steps")]
    rows = []
    for label, s in summaries.items():
        methods = s["all_orders"]["methods"]
        if not any(methods.get(m, {}).get("by_candidate") for m, _ in cols):
            continue
        cells = []
        for m, kind in cols:
            c = (methods.get(m, {}).get("by_candidate") or {}).get(kind)
            cells.append(f"{c['promoted']} / {c['opportunities']}" if c else "n/a")
        rows.append(f"| `{label}` | " + " | ".join(cells) + " |")
    if not rows:
        return []
    head = "| stream | " + " | ".join(f"{_LABELS.get(m, m)} {kind}" for m, kind in cols) + " |"
    return [head, "|" + " --- |" * (len(cols) + 1)] + rows


def ablation_table(rows: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """README "What each half does": one row per study (``{label: summary}``), pooled over all orders
    and seeds: CL-P's promotions, both methods' adaptation and the CL-P - Replay anchor difference."""
    first = next(iter(rows.values()))
    out = [
        f"| `{first['scenario']}`, {len(first['seeds'])} seeds x {len(first['orders'])} order(s) | CL-P promoted | "
        "CL-P Adapt. % | Replay Adapt. % | CL-P - Replay anchor (points) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for label, s in rows.items():
        methods, ci = s["all_orders"]["methods"], s["all_orders"]["ci"]
        d = ci["clp_minus_replay"]
        out.append(
            f"| {label} | {methods['clp']['promoted']} / {methods['clp']['opportunities']} | "
            f"{_f(ci['clp']['adapt_pct']['mean'], 2)} | {_f(ci['replay']['adapt_pct']['mean'], 2)} | "
            f"{_f(d['mean'], 2)} [{_f(d['lo'], 2)}, {_f(d['hi'], 2)}] |"
        )
    return out


def with_promotion_ci(summary: dict[str, Any], run_dir) -> dict[str, Any]:
    """``summary`` with the pooled promotion-rate CIs, computed from ``run_dir/runs.json`` when a run
    written before they existed lacks them (the same :func:`~scripts.experiments.stream_stats.promotion_ci`
    the study calls, with its ``n_boot``)."""
    import json
    from pathlib import Path

    from scripts.experiments.stream_stats import promotion_ci

    ci = summary["all_orders"]["ci"]
    missing = [m for m in summary["all_orders"]["methods"] if m in ci and "promoted_fraction" not in ci[m]]
    if not missing:
        return summary
    runs = [r for order in json.loads((Path(run_dir) / "runs.json").read_text()) for r in order["runs"]]
    n_boot = int(ci.get("n_boot", summary.get("config", {}).get("n_boot", 1000)))
    for m in missing:
        rate = promotion_ci(runs, m, n_boot=n_boot, level=float(ci.get("level", 0.95)))
        if rate is not None:
            ci[m]["promoted_fraction"] = rate
    return summary


_USAGE = (
    "usage: python -m scripts.experiments.stream_report [--ablation] LABEL=RUN_DIR [LABEL=RUN_DIR ...]\n"
    "  prints README Table II (and, where refits ran, the candidates by kind) from each run's summary.json;\n"
    "  --ablation: one row per run instead (README 'What each half does')"
)


def load_summaries(pairs: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``{label: summary}`` from ``LABEL=RUN_DIR`` arguments (see :func:`with_promotion_ci`)."""
    import json
    from pathlib import Path

    runs = {}
    for a in pairs:
        label, run = a.split("=", 1)
        runs[label] = with_promotion_ci(json.loads((Path(run) / "summary.json").read_text()), Path(run))
    return runs


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m scripts.experiments.stream_report [--ablation] LABEL=RUN_DIR ...``: print the README's
    Table II (or the ablation) from finished runs."""
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    ablation = "--ablation" in args
    pairs = [a for a in args if a != "--ablation"]
    if not pairs or any("=" not in a for a in pairs):
        print(_USAGE, file=sys.stderr)
        return 2
    try:
        runs = load_summaries(pairs)
        if ablation:
            lines = ablation_table(runs)
        else:
            kinds = kind_table(runs)
            lines = readme_table(runs) + (
                ["", "Candidates by kind, promoted / opportunities:", ""] + kinds if kinds else []
            )
    except (OSError, ValueError, KeyError) as exc:
        print(f"stream_report: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
