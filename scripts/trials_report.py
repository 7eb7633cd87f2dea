"""Summary statistics and the Markdown report of `go2trav trials` (paper, Sec. IV-D).

:func:`summarise` turns the per-trial records into the per-method ``summary.json`` entries
(success rate with its Wilson interval, mean ± std of path length, E_bad, time over
unfavourable ground and time); :func:`report_markdown` writes ``report.md`` with the paper's
numbers (``PAPER_NAV``) beside ours. Used by :mod:`scripts.trials`, which re-exports them.
"""

from __future__ import annotations

import math

PAPER_NAV = {
    "offline": {"success": "5/5", "e_bad_pct": 3.13, "path_length_m": 23.75},
    "clp": {"success": "5/5", "e_bad_pct": 2.76, "path_length_m": 24.53},
}


def wilson_ci95(k: int, n: int) -> tuple[float, float]:
    """Wilson score interval of a success proportion."""
    if n == 0:
        return (0.0, 1.0)
    z = 1.959964
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def finite_values(values):
    """The finite numbers of ``values`` (None and NaN left out) as a float array."""
    import numpy as np

    return np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)


def student_t_ci95(v) -> list[float] | None:
    """95 % Student-t interval of the mean of the sample ``v`` (n - 1 degrees of freedom, on the
    standard error); None with fewer than 2 values, where no interval exists."""
    if len(v) < 2:
        return None
    from scipy.stats import t

    mean, half = float(v.mean()), float(t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))
    return [mean - half, mean + half]


def _stats(values: list[float]) -> dict:
    """Mean, sample std and 95 % Student-t interval over trials (std and ci95 None for one trial)."""
    v = finite_values(values)
    if v.size == 0:
        return {"mean": None, "std": None, "ci95": None}
    sd = float(v.std(ddof=1)) if v.size > 1 else None
    return {"mean": float(v.mean()), "std": sd, "ci95": student_t_ci95(v)}


def summarise(results: list[dict], methods: list[str]) -> dict:
    out = {}
    for m in methods:
        rs = [r for r in results if r["method"] == m]
        k = sum(bool(r.get("success")) for r in rs)
        out[m] = {
            "trials": len(rs),
            "successes": k,
            "success_rate": k / len(rs) if rs else 0.0,
            "success_ci95": list(wilson_ci95(k, len(rs))),
            "path_length_m": _stats([r.get("path_length_m") for r in rs]),
            "e_bad_pct": _stats([r.get("e_bad_pct") for r in rs]),
            "bad_time_pct": _stats([r.get("bad_time_pct") for r in rs]),
            "time_s": _stats([r.get("time_s") for r in rs]),
            "falls": sum(int(r.get("falls", 0) or 0) for r in rs),
            "errors": [r["error"] for r in rs if r.get("error")],
            "reasons": sorted({r.get("reason", "") for r in rs}),
            # failed plans by FailureKind and recoveries by RecoveryKind, per trial (planning/recovery.py)
            "planning": [
                {
                    "trial": r["trial"],
                    "failed_plans": r.get("failed_plans"),
                    "plan_failures": r.get("plan_failures", {}),
                    "recoveries": r.get("recoveries", {}),
                }
                for r in rs
            ],
        }
    return out


def _fmt(s: dict, key: str, digits: int = 2) -> str:
    v = s[key]
    if v["mean"] is None:
        return "n/a"
    return f"{v['mean']:.{digits}f}" + ("" if v["std"] is None else f" ± {v['std']:.{digits}f}")


def report_markdown(summary: dict, scenario_name: str, n_trials: int, weights=None) -> str:
    lines = [
        f"# Navigation trials on `{scenario_name}` ({n_trials} per method)",
        "",
        f"Fusion weights of the learned methods: {list(weights) if weights is not None else 'w_sim'}.",
        "",
        "| method | success | E_bad (% touchdowns) | time over unfavourable (%) | L (m) | time (s) | paper |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m, s in summary.items():
        paper = PAPER_NAV.get(m)
        ref = f"{paper['success']}, E_bad {paper['e_bad_pct']} %, L {paper['path_length_m']} m" if paper else ""
        lines.append(
            f"| {m} | {s['successes']}/{s['trials']} | {_fmt(s, 'e_bad_pct')} | {_fmt(s, 'bad_time_pct')} | "
            f"{_fmt(s, 'path_length_m')} | {_fmt(s, 'time_s', 1)} | {ref} |"
        )
    lines += [
        "",
        "E_bad counts foot touchdowns whose contact point lies on unfavourable ground truth "
        "(the paper's 'steps taken in unfavourable regions'). Mean ± sample std over trials "
        "(the mean alone for one trial); `summary.json`'s `ci95` is the 95 % Student-t interval.",
    ]
    errs = {m: s["errors"] for m, s in summary.items() if s["errors"]}
    if errs:
        lines += ["", "## Crashed trials", ""] + [f"- {m}: {e}" for m, es in errs.items() for e in es]
    return "\n".join(lines) + "\n"
