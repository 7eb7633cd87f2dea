"""README Table II, printed from finished stream runs (paper Sec. IV-C): the pooled table with its
CIs and notes, issue 15's targets, the candidates by kind and the ablation rows.

Example::

    python -m scripts.experiments.stream_readme stream=runs/stream stream_gentle=runs/stream_gentle
    python -m scripts.experiments.stream_readme --ablation "paper protocol=DIR1" "+ refits=DIR2"

Each run's ``report.md`` is :mod:`scripts.experiments.stream_report`'s; this module only reads
``summary.json`` (and ``runs.json`` for runs older than the promotion CI).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from scripts.errors import UserError, run_entry_point
from scripts.experiments.stream_figures import METHOD_LABELS as _LABELS
from scripts.experiments.stream_report import _f, promotion_interval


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
    "usage: python -m scripts.experiments.stream_readme [--ablation] LABEL=RUN_DIR [LABEL=RUN_DIR ...]\n"
    "  prints README Table II (and, where refits ran, the candidates by kind) from each run's summary.json;\n"
    "  --ablation: one row per run instead (README 'What each half does')"
)


def load_summaries(pairs: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``{label: summary}`` from ``LABEL=RUN_DIR`` arguments (see :func:`with_promotion_ci`)."""
    from pathlib import Path

    from scripts.experiments.labelled_runs import labelled_folders, read_summaries

    what = "`go2trav stream` run"
    folders = labelled_folders(pairs, what)
    runs = read_summaries(folders, what=what)
    return {label: with_promotion_ci(summary, Path(folders[label])) for label, summary in runs.items()}


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m scripts.experiments.stream_readme [--ablation] LABEL=RUN_DIR ...``: print the README's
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
    except (OSError, ValueError, KeyError, UserError) as exc:
        print(f"stream_readme: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
