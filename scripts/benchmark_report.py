"""What `go2trav benchmark` reports: each world's figures from its step folders, the aggregate over
worlds (median and IQR), ``report.md`` and ``benchmark.png`` (see :mod:`scripts.benchmark`)."""

from __future__ import annotations

import json
import math
from pathlib import Path

#: the methods every world's trials run
METHODS = ("oracle", "offline", "naive")
#: offline's E_bad counts as matching the oracle's within this many percentage points (issue 21)
WITHIN_PP = 3.0


def _read_json(path: Path):
    return json.loads(path.read_text()) if path.is_file() else None


def world_figures(folder: Path) -> dict:
    """One world's figures from its run folders: Delta tau (the trials' weights and w_sim),
    per method E_bad, success and failed plans per trial, offline - oracle E_bad."""
    out: dict = {}
    m = _read_json(folder / "map" / "summary.json")
    if m is not None:
        out["delta_tau"] = m.get("delta_tau")
        out["delta_tau_wsim"] = (m.get("delta_tau_by_weights") or {}).get("sim")
        out["per_surface_tau"] = m.get("per_surface_tau")
    jsonl = folder / "trials" / "trials.jsonl"
    if jsonl.is_file():
        trials = [json.loads(ln) for ln in jsonl.read_text().splitlines() if ln.strip()]
        methods = {}
        for method in METHODS:
            rs = [r for r in trials if r.get("method") == method]
            e = [r["e_bad_pct"] for r in rs if r.get("e_bad_pct") is not None]
            methods[method] = {
                "trials": len(rs),
                "successes": sum(bool(r.get("success")) for r in rs),
                "e_bad_pct": sum(e) / len(e) if e else None,
                "failed_plans": [int(r.get("failed_plans") or 0) for r in rs],
                "replans": [int(r.get("replans") or 0) for r in rs],
                "path_length_m": [r.get("path_length_m") for r in rs],
                "reasons": [r.get("reason") for r in rs],
            }
        out["methods"] = methods
        on, off = methods["oracle"]["e_bad_pct"], methods["offline"]["e_bad_pct"]
        out["offline_minus_oracle_e_bad_pp"] = off - on if on is not None and off is not None else None
    return out


def _median_iqr(values) -> dict:
    import numpy as np

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "median": None, "iqr": None}
    q1, med, q3 = np.percentile(v, [25, 50, 75])
    return {"n": int(v.size), "median": float(med), "iqr": [float(q1), float(q3)]}


def aggregate(records: list[dict]) -> dict:
    """Figures over worlds: median and IQR of Delta tau and of offline - oracle E_bad; worlds
    where offline is within :data:`WITHIN_PP` of the oracle; success and failed plans per trial."""
    import numpy as np

    diffs = [r.get("offline_minus_oracle_e_bad_pp") for r in records]
    known = [d for d in diffs if d is not None]
    per_method = {}
    for method in METHODS:
        ms = [r["methods"][method] for r in records if "methods" in r]
        fp = [x for m in ms for x in m["failed_plans"]]
        n, k = sum(m["trials"] for m in ms), sum(m["successes"] for m in ms)
        per_method[method] = {
            "trials": n,
            "successes": k,
            "success_rate": k / n if n else None,
            "e_bad_pct": _median_iqr([m["e_bad_pct"] for m in ms]),
            "failed_plans_per_trial": {
                "median": float(np.median(fp)) if fp else None,
                "max": int(max(fp)) if fp else None,
            },
        }
    step_wall: dict[str, list[float]] = {}
    for r in records:
        for st in r.get("steps", []):
            step_wall.setdefault(st["step"], []).append(st["wall_s"])
    return {
        "worlds": len(records),
        "worlds_failed": sum(1 for r in records if r.get("error")),
        "world_wall_s": _median_iqr([r.get("wall_s") for r in records]),
        "step_wall_s": {k: _median_iqr(v) for k, v in step_wall.items()},
        "delta_tau": _median_iqr([r.get("delta_tau") for r in records]),
        "delta_tau_wsim": _median_iqr([r.get("delta_tau_wsim") for r in records]),
        "offline_minus_oracle_e_bad_pp": _median_iqr(diffs),
        "offline_within_pp": WITHIN_PP,
        "offline_within_worlds": sum(1 for d in known if d <= WITHIN_PP),
        "offline_within_of": len(known),
        "methods": per_method,
    }


def format_value(v, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}f}"


def _mi(s: dict, digits: int = 3) -> str:
    if s["median"] is None:
        return "n/a"
    return f"{s['median']:.{digits}f} [{s['iqr'][0]:.{digits}f}, {s['iqr'][1]:.{digits}f}]"


def report_markdown(summary: dict) -> str:
    a = summary["aggregate"]
    b = summary["budget"]
    lines = [
        f"# Generated-worlds benchmark ({a['worlds']} worlds, seed {summary['seed']})",
        "",
        f"Per world: collect {b['collect_minutes']} min ({b['views']} views), train, map {b['map_minutes']} min, "
        f"{b['trials']} trial(s) each of {', '.join(METHODS)} (limit {b['max_time_s']} sim s). "
        f"Fusion weights: `{summary['weights']}`. Wall time {summary['wall_s'] / 60:.1f} min "
        f"with {summary['workers']} worker(s).",
        "",
        "| world | size (m) | start-goal (m) | surfaces (friction, + favourable) | Delta tau | Delta tau (w_sim) "
        "| E_bad oracle / offline / naive (%) | offline - oracle (pp) | success o/off/n | failed plans o/off/n "
        "| wall (min) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for w, r in zip(summary["worlds"], summary["per_world"]):
        surf = ", ".join(f"{v['friction']:.2f}{'+' if v['favorable'] else ''}" for v in w["surfaces"].values())
        ms = r.get("methods") or {}

        def col(key, fmt, ms=ms):
            return " / ".join(fmt(ms[m][key]) if m in ms else "n/a" for m in METHODS)

        success = " / ".join(f"{ms[m]['successes']}/{ms[m]['trials']}" if m in ms else "n/a" for m in METHODS)
        lines.append(
            f"| {w['world']} | {w['size_m'][0]:.1f} x {w['size_m'][1]:.1f} | {w['goal_distance_m']:.1f} | {surf} "
            f"| {format_value(r.get('delta_tau'))} | {format_value(r.get('delta_tau_wsim'))} | {col('e_bad_pct', lambda v: format_value(v, 2))} "
            f"| {format_value(r.get('offline_minus_oracle_e_bad_pp'), 2)} "
            f"| {success} "
            f"| {col('failed_plans', lambda v: ','.join(map(str, v)) or '-')} | {r.get('wall_s', 0) / 60:.1f} |"
        )
    lines += [
        "",
        "## Over worlds (median [IQR])",
        "",
        "| figure | value | issue 21 target |",
        "| --- | --- | --- |",
        f"| Delta tau ({summary['weights']}) | {_mi(a['delta_tau'])} | median >= 0.45 |",
        f"| Delta tau (w_sim) | {_mi(a['delta_tau_wsim'])} | reported |",
        f"| offline - oracle E_bad (pp) | {_mi(a['offline_minus_oracle_e_bad_pp'], 2)} | |",
        f"| worlds with offline within {a['offline_within_pp']:g} pp of oracle | {a['offline_within_worlds']} of "
        f"{a['offline_within_of']} | >= 8 of 10 |",
    ]
    for m, s in a["methods"].items():
        fp = s["failed_plans_per_trial"]
        lines.append(
            f"| {m}: success, failed plans per trial (median, max) | {s['successes']}/{s['trials']}, "
            f"{format_value(fp['median'], 1)}, {fp['max'] if fp['max'] is not None else 'n/a'} "
            f"| {'100 %, median <= 5' if m == 'offline' else ''} |"
        )
    lines += [
        "",
        "Wall time per world, median [IQR] over worlds (s): "
        + "; ".join(f"{k} {_mi(v, 0)}" for k, v in a.get("step_wall_s", {}).items())
        + f"; whole world {_mi(a['world_wall_s'], 0)}.",
    ]
    errors = [(r["world"], r["error"]) for r in summary["per_world"] if r.get("error")]
    if errors:
        lines += ["", "## Failed worlds", ""] + [f"- world {w}: {e}" for w, e in errors]
    lines += [
        "",
        "Delta tau: mean tau on favourable minus unfavourable ground-truth cells (the map step's protocol). "
        "E_bad: share of foot touchdowns on unfavourable ground, mean over a world's trials. Worlds come from "
        "`envs.world.generator` (see docs/scenarios.md); each has a bad-free oracle route and a straight "
        "start-goal line that crosses bad ground.",
        "",
        "![benchmark](benchmark.png)",
    ]
    return "\n".join(lines) + "\n"


def benchmark_figure(summary: dict):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    recs = summary["per_world"]
    x = np.arange(len(recs))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.2))

    def vals(key):
        return [np.nan if r.get(key) is None else r[key] for r in recs]

    ax1.bar(x - 0.2, vals("delta_tau"), 0.4, label=f"weights {summary['weights']}")
    ax1.bar(x + 0.2, vals("delta_tau_wsim"), 0.4, label="w_sim")
    ax1.axhline(0.45, color="k", ls="--", lw=1, label="target 0.45")
    ax1.set(xlabel="world", ylabel="Delta tau", title="map contrast per world", xticks=x)
    ax1.legend(fontsize=8)
    for j, m in enumerate(METHODS):
        e = [
            np.nan if (r.get("methods") or {}).get(m, {}).get("e_bad_pct") is None else r["methods"][m]["e_bad_pct"]
            for r in recs
        ]
        ax2.bar(x + (j - 1) * 0.27, e, 0.27, label=m)
    ax2.set(xlabel="world", ylabel="E_bad (% touchdowns)", title="touchdowns on unfavourable ground", xticks=x)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_outputs(out: Path, summary: dict) -> None:
    from scripts.io import save_figure_atomic, write_json_atomic, write_text_atomic

    write_json_atomic(out / "summary.json", summary)
    write_text_atomic(out / "report.md", report_markdown(summary))
    save_figure_atomic(benchmark_figure(summary), out / "benchmark.png")
