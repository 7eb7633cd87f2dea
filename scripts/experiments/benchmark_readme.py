"""The README's generated-worlds benchmark section (issue 21), printed from finished benchmark runs.

Example::

    python -m scripts.experiments.benchmark_readme variance=runs/benchmark ema=runs/benchmark_ema

For each ``LABEL=DIR`` (the first is the default fusion, the others its alternatives) it prints the
run's own tables from ``DIR/summary.json`` (:func:`scripts.benchmark_report.report_markdown`: the
per-world table, the figures over worlds and the step wall times), then issue 21's targets, met or
not, for each run, and which fusion the rule below picks.

**The fusion rule** (commit ``FUSION-VARIANCE``, written down before either run): of two
``go2trav benchmark --worlds 10 --seed 0`` runs that differ only in ``map.temporal``, the better one
has more worlds with offline E_bad within 3 pp of oracle's; ties go to the higher median Delta tau
(the trials' weights), then to fewer failed plans (offline's, summed over every trial), then to
``ema`` (the paper's). :func:`fusion_choice` applies it.
"""

from __future__ import annotations

import sys
from typing import Any, Mapping, Sequence

from scripts.benchmark_report import format_value, report_markdown
from scripts.errors import UserError, run_entry_point
from scripts.experiments.labelled_runs import read_labelled_summaries

#: issue 21's benchmark targets: median Delta tau, worlds within 3 pp of oracle, failed plans per trial
MIN_MEDIAN_DELTA_TAU = 0.45
MIN_WORLDS_WITHIN = 8
MAX_MEDIAN_FAILED_PLANS = 5
#: the fusion the rule's last tie goes to (the paper's)
PAPER_FUSION = "ema"


def _word(ok: bool) -> str:
    return "met" if ok else "**not met**"


def run_tables(summary: Mapping[str, Any]) -> list[str]:
    """The run's ``report.md`` from its "Per world" line through its step wall times, without headings."""
    lines = report_markdown(dict(summary)).splitlines()
    start = next(k for k, line in enumerate(lines) if line.startswith("Per world:"))
    stop = next(k for k, line in enumerate(lines) if line.startswith("Wall time per world"))
    kept = [line for line in lines[start : stop + 1] if not line.startswith("#")]
    return [line for k, line in enumerate(kept) if line or (k and kept[k - 1])]  # one blank line where a heading was


def offline_failed_plans(summary: Mapping[str, Any]) -> tuple[int, int | None]:
    """Offline's failed plans summed over every world's trials, and the world with the most (None if none)."""
    per_world = [
        (sum((r.get("methods") or {}).get("offline", {}).get("failed_plans", [])), r) for r in summary["per_world"]
    ]
    total = sum(n for n, _ in per_world)
    worst = max(per_world, key=lambda nr: nr[0], default=(0, None))
    return total, (worst[1]["world"] if worst[0] > 0 else None)


def issue21_targets(summary: Mapping[str, Any]) -> list[tuple[str, bool]]:
    """Issue 21's four targets as (sentence part with the measured figure, met) pairs."""
    a = summary["aggregate"]
    tau = a["delta_tau"]["median"]
    off = a["methods"]["offline"]
    fp = off["failed_plans_per_trial"]
    _, worst = offline_failed_plans(summary)
    return [
        (
            f"median Δτ {format_value(tau)} (≥ {MIN_MEDIAN_DELTA_TAU})",
            tau is not None and tau >= MIN_MEDIAN_DELTA_TAU,
        ),
        (
            f"offline within {a['offline_within_pp']:g} pp of oracle on {a['offline_within_worlds']} of "
            f"{a['offline_within_of']} worlds (≥ {MIN_WORLDS_WITHIN} of 10)",
            a["offline_within_worlds"] >= MIN_WORLDS_WITHIN,
        ),
        (
            f"offline success {off['successes']}/{off['trials']} (100 %)",
            off["trials"] > 0 and off["successes"] == off["trials"],
        ),
        (
            f"failed plans median {format_value(fp['median'], 1)} per trial (≤ {MAX_MEDIAN_FAILED_PLANS}; max "
            f"{fp['max']}{f', world {worst}' if worst is not None else ''})",
            fp["median"] is not None and fp["median"] <= MAX_MEDIAN_FAILED_PLANS,
        ),
    ]


def fusion_key(label: str, summary: Mapping[str, Any]) -> tuple:
    """The rule's order (larger is better): worlds within 3 pp, median Delta tau, fewer failed plans, the paper's."""
    a = summary["aggregate"]
    tau = a["delta_tau"]["median"]
    return (
        a["offline_within_worlds"],
        -1.0 if tau is None else tau,
        -offline_failed_plans(summary)[0],
        label == PAPER_FUSION,
    )


def fusion_choice(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """The label the fusion rule picks among runs that differ only in ``map.temporal``."""
    return max(summaries, key=lambda label: fusion_key(label, summaries[label]))


def section(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """The README section: each run's tables, then the targets and the rule's choice."""
    labels = list(summaries)
    out: list[str] = []
    for k, label in enumerate(labels):
        tables = run_tables(summaries[label])
        tag = " (default)" if k == 0 else ""
        out += [f"**`{label}`{tag}.** " + tables[0]] + tables[1:] + [""]
    for label in labels:
        parts = issue21_targets(summaries[label])
        out.append(f"- Issue 21's targets, `{label}`: " + "; ".join(f"{text}: {_word(ok)}" for text, ok in parts) + ".")
    choice = fusion_choice(summaries)
    keys = {label: fusion_key(label, summaries[label]) for label in labels}
    out.append(
        "- The fusion rule picks `"
        + choice
        + "` ("
        + "; ".join(
            f"`{label}`: {key[0]} worlds within 3 pp, median Δτ {format_value(key[1])}, {-key[2]} failed plans"
            for label, key in keys.items()
        )
        + ")"
        + (", the default." if choice == labels[0] else f": **not** the default `{labels[0]}`.")
    )
    return "\n".join(out) + "\n"


def load(pairs: Sequence[str]) -> dict[str, dict]:
    """``LABEL=DIR`` arguments -> {label: DIR/summary.json}; a bad one raises a one-line UserError."""
    return read_labelled_summaries(pairs, ("aggregate", "per_world", "worlds", "budget"), "`go2trav benchmark` run")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    try:
        summaries = load(args)
    except UserError as exc:
        print(f"benchmark_readme: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    sys.stdout.write(section(summaries))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
