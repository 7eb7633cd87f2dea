"""The README's "Quick run at this commit" table: headline figures of two `reproduce` runs side by side.

Example::

    python -m scripts.experiments.quick_table runs/quick_before runs/quick_now

Prints a Markdown table (figure | OLD | NEW) read from each run folder's step summaries:
the collected samples (collect/summary.json), Table I and the distance diagnosis
(train/report.json), Delta tau (map/summary.json), Table II (stream*/summary.json), the
navigation trials with slip and with w_sim weights (trials/ and trials_wsim/summary.json), the
campaign (campaign/summary.json) and the wall time (reproduce.json). A figure a run lacks shows
as "–". With one run folder it prints that run's column alone (README "Full run, step by step").
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from scripts.errors import UserError, run_entry_point


def _load(run: Path, rel: str) -> dict | None:
    p = run / rel
    return json.loads(p.read_text()) if p.is_file() else None


def _mean(v) -> str:
    v = v.get("mean") if isinstance(v, dict) else v
    return "n/a" if v is None else f"{v:.2f}"


def figures(run: str | Path) -> dict[str, str]:
    """Figure name -> formatted value for one `reproduce` run folder."""
    run = Path(run)
    out: dict[str, str] = {}
    collect = _load(run, "collect/summary.json")
    if collect and "samples" in collect:
        out["collect: samples"] = str(collect["samples"])
    train = _load(run, "train/report.json")
    for k in ("planar_slip_m", "traction_index") if train else ():
        v = train["indicators"][k]
        out[f"Table I {k}: MAE / R² / C80"] = f"{v['mae']:.4g} / {v['r2']:.3f} / {v['c80']:.1f} %"
    slip_by_distance = ((train or {}).get("distance") or {}).get("groups", {}).get("all", {}).get("planar_slip_m")
    if slip_by_distance and slip_by_distance.get("far_to_near_mae") is not None:
        out["distance diagnosis: slip MAE farthest / nearest bin"] = f"{slip_by_distance['far_to_near_mae']:.3f}"
    mp = _load(run, "map/summary.json")
    if mp:
        m = mp["delta_tau_by_weights"]
        out["Δτ sim / real / slip"] = f"{m['sim']:.3f} / {m['real']:.3f} / {m['slip']:.3f}"
    for stream in ("stream", "stream_gentle"):
        st = _load(run, f"{stream}/summary.json")
        ms = (st.get("all_orders", {}).get("methods") or st["methods"]) if st else {}
        for meth in ("clp", "replay"):
            if meth in ms:
                v = ms[meth]
                out[f"Table II {stream}, {meth}: Adapt / Lab / Anchor % (promoted)"] = (
                    f"{v['adapt_pct']:.2f} / {v['lab_pct']:.2f} / {v['anchor_nll_pct']:.2f} "
                    f"({v['promoted']} of {v['opportunities']})"
                )
    for step, weights in (("trials", ""), ("trials_wsim", ", w_sim")):
        tr = _load(run, f"{step}/summary.json")
        for meth, v in (tr["methods"] if tr else {}).items():
            out[f"trials ({tr['scenario']}{weights}), {meth}: success, E_bad, L"] = (
                f"{v['successes']}/{v['trials']}, {_mean(v['e_bad_pct'])} %, {_mean(v['path_length_m'])} m"
            )
    camp = _load(run, "campaign/summary.json")
    for meth, v in (camp["methods"] if camp else {}).items():
        rows = v["per_trial"]
        promoted = sum(int(t.get("promoted") or 0) for t in rows)
        rejected = sum(int(t.get("gate_rejected") or 0) for t in rows)
        out[f"campaign (novel_sim), {meth}: success, E_bad early → late %, L early → late m, promoted / rejected"] = (
            f"{sum(bool(t['success']) for t in rows)}/{len(rows)}, "
            f"{_mean(v.get('early_e_bad_pct'))} → {_mean(v.get('late_e_bad_pct'))}, "
            f"{_mean(v.get('early_path_length_m'))} → {_mean(v.get('late_path_length_m'))}, {promoted} / {rejected}"
        )
    rep = _load(run, "reproduce.json")
    if rep:
        out["wall time"] = f"{rep['wall_s'] / 60:.1f} min"
    return out


def table(*runs: str | Path, labels: tuple[str, ...] = ()) -> str:
    """Markdown table, one column per run folder (labels default to before / now, or "value" alone)."""
    labels = tuple(labels) or (("before", "now") if len(runs) == 2 else ("value",) * len(runs))
    cols = [figures(r) for r in runs]
    lines = ["| figure | " + " | ".join(labels) + " |", "|" + " --- |" * (len(runs) + 1)]
    keys = {k: None for c in cols for k in c}
    lines += [f"| {k} | " + " | ".join(c.get(k, "–") for c in cols) + " |" for k in keys]
    return "\n".join(lines) + "\n"


USAGE = "usage: python -m scripts.experiments.quick_table [OLD_RUN] NEW_RUN [OLD_LABEL NEW_LABEL]"


def check_run(run: str | Path) -> None:
    """A run folder ``table`` can read: a folder holding at least one readable step summary (else UserError)."""
    run = Path(run)
    if not run.is_dir():
        raise UserError(f"run folder {str(run)!r} is not a folder")
    try:
        if not figures(run):
            raise UserError(f"run folder {str(run)!r} holds none of the step summaries (collect/summary.json, ...)")
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(
            f"run folder {str(run)!r}: a step summary cannot be read ({type(exc).__name__}: {exc})"
        ) from None


def main(argv: list[str] | None = None) -> int:
    """Print :func:`table` of one or two run folders; bad arguments get one line and exit status 2."""
    args = sys.argv[1:] if argv is None else argv
    try:
        if len(args) not in (1, 2, 4) or any(a.startswith("-") for a in args):
            raise UserError(f"expected RUN, OLD_RUN NEW_RUN or OLD_RUN NEW_RUN OLD_LABEL NEW_LABEL, got {args!r}")
        for run in args[:2]:
            check_run(run)
    except UserError as exc:
        print(f"quick_table: error: {exc} ({USAGE})", file=sys.stderr)
        return 2
    print(table(*args[:2], labels=tuple(args[2:4])), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
