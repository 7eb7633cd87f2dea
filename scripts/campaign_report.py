"""The outputs of ``go2trav campaign``: summary.json, report.md, campaign.png, paths.png, trials.jsonl.

Early is trials 1-2 of a chain, late its last 3 (fewer when the chain is shorter); each
figure is first averaged within a chain, then over seeds: mean and a 95 % Student-t
interval over seeds (none with one seed). The report also checks the figures against the
targets of issue 16 ("Done when") and says, for each, whether the run met it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from scripts.trials_report import finite_values, student_t_ci95

EARLY = (1, 2)
LATE_N = 3
PER_TRIAL_KEYS = ("trial", "seed", "success", "e_bad_pct", "path_length_m", "time_s", "promoted", "gate_rejected")


def over_seeds(values: list[float]) -> dict:
    """Mean and 95 % Student-t interval of per-seed values (``ci95`` None with fewer than 2)."""
    v = finite_values(values)
    mean = float(v.mean()) if v.size else None
    return {"mean": mean, "ci95": student_t_ci95(v), "per_seed": list(values)}


def candidate_summary(rows: list[dict]) -> dict | None:
    """What the gate of Eq. (paper_promotion_gate) saw in every candidate of ``rows`` (the trials'
    ``candidates``): the decisions by reason and the relative changes (J(cand) - J(cur)) / |J(cur)|,
    in %, of the anchor NLL J_anc and the recent NLL J_rec (median, 10th and 90th percentile)."""
    from collections import Counter

    from traversability.contacts.indicators import INDICATORS
    from traversability.continual.gate import ANCHOR_SCALE_FLOOR, relative_change

    cands = [c for r in rows for c in r.get("candidates") or []]
    if not cands:
        return None

    def pct(which: str, keep) -> dict | None:
        v = [
            100.0 * relative_change(c[f"{which}_cand"], c[f"{which}_cur"])
            for c in cands
            if keep(c) and math.isfinite(c[f"{which}_cand"])
        ]
        if not v:
            return None
        q10, q50, q90 = np.percentile(v, [10, 50, 90])
        return {"median": float(q50), "p10": float(q10), "p90": float(q90), "n": len(v)}

    by_indicator = [
        100.0
        * (np.asarray(c["J_anc_by_indicator_cand"]) - np.asarray(c["J_anc_by_indicator_cur"]))
        / max(abs(c["J_anc_cur"]), ANCHOR_SCALE_FLOOR)
        for c in cands
        if c.get("J_anc_by_indicator_cand") is not None and c.get("J_anc_by_indicator_cur") is not None
    ]
    return {
        "n": len(cands),
        "reasons": dict(Counter(c["reason"] for c in cands)),
        # the median change of each indicator's share of J_anc, % of J_anc(cur): where it comes from
        "anchor_change_by_indicator_pct": (
            dict(zip(INDICATORS, np.median(np.stack(by_indicator), axis=0).tolist())) if by_indicator else None
        ),
        "anchor_change_pct": pct("J_anc", lambda c: True),
        "recent_change_pct": pct("J_rec", lambda c: True),
        "rejected_anchor_change_pct": pct("J_anc", lambda c: c["reason"] == "anchor_degraded"),
        # refit candidates (ContinualConfig.refit_every) beside the step ones, where there are any
        **(
            {
                "by_candidate": {
                    kind: {
                        "reasons": dict(Counter(c["reason"] for c in cands if c.get("candidate") == kind)),
                        "anchor_change_pct": pct("J_anc", lambda c, kind=kind: c.get("candidate") == kind),
                        "recent_change_pct": pct("J_rec", lambda c, kind=kind: c.get("candidate") == kind),
                    }
                    for kind in ("steps", "refit")
                }
            }
            if any(c.get("candidate") == "refit" for c in cands)
            else {}
        ),
    }


def _mean_of(rows: list[dict], key: str) -> float | None:
    """Mean of ``key`` over the rows that hold it (a crashed trial holds no metrics); None if none does."""
    v = [r.get(key) for r in rows if r.get(key) is not None]
    return float(np.mean(v)) if v else None


def _window_mean(rows: list[dict], key: str, trials: set[int]) -> float | None:
    return _mean_of([r for r in rows if r["trial"] in trials], key)


def summarise(results: list[dict], methods: list[str], seeds: list[int], n_trials: int) -> dict:
    """Per method: per-trial rows, early / late E_bad and L over seeds, success, promotions, retention."""
    early = set(EARLY) & set(range(1, n_trials + 1))
    late = set(range(max(1, n_trials - LATE_N + 1), n_trials + 1))
    out = {}
    for m in methods:
        camp = sorted((r for r in results if r["method"] == m and r["phase"] == "campaign"), key=_order)
        ret = [r for r in results if r["method"] == m and r["phase"] == "retention"]
        by_seed = {s: [r for r in camp if r["seed"] == s] for s in seeds}
        s_out = {"per_trial": [{k: r.get(k) for k in PER_TRIAL_KEYS} for r in camp]}
        for name, window in (("early", early), ("late", late)):
            for key in ("e_bad_pct", "path_length_m"):
                s_out[f"{name}_{key}"] = over_seeds([_window_mean(by_seed[s], key, window) for s in seeds])
        s_out["success_rate"] = float(np.mean([bool(r.get("success")) for r in camp])) if camp else None
        for key, field in (("promotions_per_seed", "promoted"), ("gate_rejections_per_seed", "gate_rejected")):
            s_out[key] = {  # None for a seed whose chain has not run yet
                str(s): int(sum(r.get(field) or 0 for r in by_seed[s])) if by_seed[s] else None for s in seeds
            }
        s_out["candidates"] = candidate_summary(camp)
        s_out["errors"] = [r["error"] for r in camp + ret if r.get("error")]
        s_out["wall_s_per_trial"] = float(np.mean([r["wall_s"] for r in camp])) if camp else None
        if ret:
            ret_by_seed = {s: [r for r in ret if r["seed"] == s] for s in seeds}
            s_out["retention"] = {
                "trials": len(ret),
                "success_rate": float(np.mean([bool(r.get("success")) for r in ret])),
                **{
                    key: over_seeds([_mean_of(rs, key) for rs in ret_by_seed.values()])
                    for key in ("e_bad_pct", "path_length_m")
                },
            }
        else:
            s_out["retention"] = None
        out[m] = s_out
    return out


def _order(r: dict) -> tuple:
    return (r["seed"], r["trial"])


def _mean(s: dict | None):
    return None if s is None else s["mean"]


def checks(methods: dict) -> list[tuple[str, bool | None, str]]:
    """The issue's "Done when" targets, each (text, met or None when not measurable, measured)."""
    rows: list[tuple[str, bool | None, str]] = []

    def fmt(v):
        return "n/a" if v is None else f"{v:.2f}"

    off, clp, ora = methods.get("offline"), methods.get("clp"), methods.get("oracle")
    if off:
        e, l_ = _mean(off["early_e_bad_pct"]), _mean(off["late_e_bad_pct"])
        ok = None if e is None or l_ is None or e == 0 else abs(l_ - e) <= 0.3 * e
        rows.append(("Offline late E_bad within ±30 % of its early E_bad", ok, f"{fmt(e)} % -> {fmt(l_)} %"))
        if ora:
            o = _mean(ora["late_e_bad_pct"])
            ok = None if l_ is None or o is None else l_ >= o + 5.0
            rows.append(("Offline late E_bad >= 5 pp above oracle's", ok, f"{fmt(l_)} % vs oracle {fmt(o)} %"))
    if clp:
        e, l_ = _mean(clp["early_e_bad_pct"]), _mean(clp["late_e_bad_pct"])
        ok = None if e is None or l_ is None else l_ <= 0.5 * e
        rows.append(("CL-P late E_bad <= 50 % of its early E_bad", ok, f"{fmt(e)} % -> {fmt(l_)} %"))
        if off:
            o = _mean(off["late_e_bad_pct"])
            ok = None if l_ is None or o is None else l_ <= 0.5 * o
            rows.append(("CL-P late E_bad <= 50 % of Offline's late E_bad", ok, f"{fmt(l_)} % vs {fmt(o)} %"))
        sr = clp["success_rate"]
        rows.append(
            ("CL-P success rate 100 %", None if sr is None else sr == 1.0, f"{fmt(None if sr is None else 100 * sr)} %")
        )
        pps = clp["promotions_per_seed"]
        ok = None if None in pps.values() else all(v >= 1 for v in pps.values())
        rows.append(("CL-P promoted >= 1 candidate in every seed", ok, str(pps)))
        if clp["retention"] and off and off["retention"]:
            c, o = _mean(clp["retention"]["e_bad_pct"]), _mean(off["retention"]["e_bad_pct"])
            ok = None if c is None or o is None else abs(c - o) <= 1.0
            rows.append(("CL-P retention E_bad within 1 pp of Offline's", ok, f"{fmt(c)} % vs {fmt(o)} %"))
    return rows


def _cell(s: dict | None, digits: int = 2) -> str:
    if s is None or s["mean"] is None:
        return "n/a"
    ci = s["ci95"]
    return f"{s['mean']:.{digits}f}" + (f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]" if ci else "")


def report_markdown(summary: dict) -> str:
    ms = summary["methods"]
    ret = summary["retention_scenario"]
    lines = [
        f"# Campaign on `{summary['scenario']}`: {summary['trials']} trials x seeds {summary['seeds']}",
        "",
        "Each (method, seed) is a chain of trials in sequence; clp and replay carry their learner "
        "from trial to trial, the map starts empty in every trial. Early = trials 1-2, late = the "
        "last 3; mean [95 % CI over seeds].",
        "",
        "| method | success | E_bad early (%) | E_bad late (%) | L early (m) | L late (m) | promoted per seed |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for m, s in ms.items():
        sr = "n/a" if s["success_rate"] is None else f"{100 * s['success_rate']:.0f} %"
        lines.append(
            f"| {m} | {sr} | {_cell(s['early_e_bad_pct'])} | {_cell(s['late_e_bad_pct'])} | "
            f"{_cell(s['early_path_length_m'])} | {_cell(s['late_path_length_m'])} | "
            f"{', '.join('n/a' if v is None else str(v) for v in s['promotions_per_seed'].values())} |"
        )
    if ret:
        lines += [
            "",
            f"## Navigation after adaptation: retention on `{ret}`",
            "",
            "Each method's final model (clp, replay: the deployed model after the last trial; offline: "
            "the trained model), frozen; naive and oracle as references.",
            "",
            "| method | success | E_bad (%) | L (m) |",
            "| --- | --- | --- | --- |",
        ]
        for m, s in ms.items():
            r = s["retention"]
            if r:
                lines.append(
                    f"| {m} | {100 * r['success_rate']:.0f} % | {_cell(r['e_bad_pct'])} | {_cell(r['path_length_m'])} |"
                )
    with_cands = {m: s["candidates"] for m, s in ms.items() if s.get("candidates")}
    if with_cands:
        rho = summary.get("rho_max")
        lines += [
            "",
            "## Candidates: what the gate saw",
            "",
            "Relative change of each candidate's NLL against the deployed model's, in % "
            "(Eq. paper_promotion_gate): anchor J_anc (allowed: +"
            + ("n/a" if rho is None else f"{100 * rho:.2f}")
            + " %) and recent validation J_rec (must fall); median [10th, 90th percentile] over all "
            "candidates of all seeds.",
            "",
            "| method | candidates | promoted | anchor-rejected | recent-rejected | ΔJ_anc (%) | ΔJ_rec (%) |",
            "| --- | --- | --- | --- | --- | --- | --- |",
        ]
        for m, c in with_cands.items():

            def q(d):
                return "n/a" if d is None else f"{d['median']:+.2f} [{d['p10']:+.2f}, {d['p90']:+.2f}]"

            rows = [(m, c)] + [(f"{m}, {kind} candidates", k) for kind, k in c.get("by_candidate", {}).items()]
            for label, k in rows:
                rs = k["reasons"]
                lines.append(
                    f"| {label} | {sum(rs.values())} | {rs.get('promoted', 0)} | {rs.get('anchor_degraded', 0)} | "
                    f"{rs.get('recent_not_improved', 0)} | {q(k['anchor_change_pct'])} | {q(k['recent_change_pct'])} |"
                )
        split = {m: c["anchor_change_by_indicator_pct"] for m, c in with_cands.items()}
        split = {m: v for m, v in split.items() if v}
        if split:
            names = list(next(iter(split.values())))
            lines += [
                "",
                "Where the change of J_anc comes from: median change of each indicator's share of J_anc, "
                "% of J_anc(cur) (the shares add up to J_anc).",
                "",
                "| method | " + " | ".join(names) + " |",
                "| --- | " + " | ".join("---" for _ in names) + " |",
            ]
            lines += [f"| {m} | " + " | ".join(f"{v[n]:+.2f}" for n in names) + " |" for m, v in split.items()]
    lines += ["", "## Targets (issue 16)", "", "| target | met | measured |", "| --- | --- | --- |"]
    for text, ok, measured in checks(ms):
        lines.append(f"| {text} | {'n/a' if ok is None else 'yes' if ok else 'no'} | {measured} |")
    lines += ["", f"Wall time {summary['wall_s'] / 60:.1f} min (this run; a resumed run counts its own part)."]
    errs = [(m, e) for m, s in ms.items() for e in s["errors"]]
    if errs:
        lines += ["", "## Crashed trials", ""] + [f"- {m}: {e}" for m, e in errs]
    lines += ["", "![campaign](campaign.png)", "", "![paths](paths.png)"]
    return "\n".join(lines) + "\n"


def campaign_figure(summary: dict):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    cmap = plt.get_cmap("tab10")
    for i, (m, s) in enumerate(summary["methods"].items()):
        rows = s["per_trial"]
        trials = sorted({r["trial"] for r in rows})
        for ax, key in zip(axes, ("e_bad_pct", "path_length_m")):
            stats = [over_seeds([r[key] for r in rows if r["trial"] == k]) for k in trials]
            mean = np.array([np.nan if st["mean"] is None else st["mean"] for st in stats])
            ax.plot(trials, mean, "o-", color=cmap(i), label=m)
            if all(st["ci95"] for st in stats):
                lo, hi = (np.array([st["ci95"][j] for st in stats]) for j in (0, 1))
                ax.fill_between(trials, lo, hi, color=cmap(i), alpha=0.2)
    from matplotlib.ticker import MaxNLocator

    for ax in axes:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].set(xlabel="trial", ylabel="E_bad (% touchdowns on unfavourable ground)")
    axes[1].set(xlabel="trial", ylabel="path length L (m)")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"{summary['scenario']}: mean over seeds {summary['seeds']} (bands: 95 % CI)")
    return fig


def write_outputs(out: Path, exp, results: list[dict], wall_s: float) -> dict:
    """Write summary.json, report.md, campaign.png, paths.png and a sorted trials.jsonl; returns the summary."""
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world
    from scripts.io import save_figure_atomic, write_json_atomic, write_text_atomic
    from scripts.trials import paths_figure

    cc = exp.campaign
    methods, seeds = list(cc.methods), list(cc.seeds)
    results = sorted(results, key=lambda r: (methods.index(r["method"]), r["phase"] != "campaign", *_order(r)))
    scenario = load_scenario(exp.scenario)
    summary = {
        "scenario": scenario.name,
        "retention_scenario": cc.retention_scenario if cc.retention_trials else None,
        "trials": cc.trials,
        "seeds": seeds,
        "retention_trials": cc.retention_trials if cc.retention_scenario else 0,
        "model": exp.trials.model,
        "wall_s": round(wall_s, 1),
        "rho_max": exp.continual.rho_max,
        "methods": summarise(results, methods, seeds, cc.trials),
    }
    if not cc.retention_scenario:
        summary["retention_scenario"] = None
    write_text_atomic(out / "trials.jsonl", "".join(json.dumps(r) + "\n" for r in results))
    write_json_atomic(out / "summary.json", summary)
    write_text_atomic(out / "report.md", report_markdown(summary))
    save_figure_atomic(campaign_figure(summary), out / "campaign.png")
    first_seed = seeds[0]
    shown = [
        {**r, "method": f"{r['method']} trial {r['trial']}"}
        for r in results
        if r["phase"] == "campaign" and r["seed"] == first_seed and r["trial"] in (1, cc.trials)
    ]
    with build_world(scenario) as world:
        gt = world.ground_truth
        fig = paths_figure(shown, world.textures, gt)
        ax = fig.axes[0]
        res = 0.1
        bad = ~gt.favorable_raster(res)  # outlined: unfavourable ground may look benign (novel_sim)
        xs, ys = ((np.arange(n) + 0.5) * res for n in bad.shape)
        ax.contour(xs, ys, bad.T.astype(float), levels=[0.5], colors="red", linewidths=1.0, linestyles="--")
        ax.set_title(f"{scenario.name}: first and last trial of each method (seed {first_seed}); red: unfavourable")
        save_figure_atomic(fig, out / "paths.png")
    return summary
