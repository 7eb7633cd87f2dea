"""Closed-loop navigation trials: Offline vs CL-P, with oracle and naive baselines (paper, Sec. IV-D).

Example::

    go2trav trials --scenario paper_sim --model runs/train/model.pt \\
        --methods offline,clp,naive,oracle --trials 5 --seed 0 --workers 2 --out runs/trials

Each trial starts from the scenario's start pose (perturbed by ``--start-jitter`` m/rad,
seeded per trial; 0 gives identical starts) and ends at success (within 0.2 m and 0.25 rad
of the goal), a fall, or 180 s of sim time. Writes ``OUT/trials.jsonl`` (one line per
trial, written as each finishes), ``OUT/summary.json`` (per method: trials, success_rate,
success_ci95, path_length_m, e_bad_pct, time_s), ``OUT/report.md`` (the paper's numbers
beside ours), ``OUT/paths.png`` (every path on the ground-truth map) and
``OUT/tau_<method>.png`` (the final tau map of the first trial of each learned method).
``--workers`` runs trials in a process pool; ``--backend ray`` (extra ``dist``) runs the
same trial function as Ray tasks. A trial that crashes is recorded as failed with its error.
``--record mcap`` also writes ``OUT/recordings/<method>_trial<k>.mcap`` per trial (ROS 2
topics /tf, /traversability, /plan, /camera/image/compressed, /touchdowns; open it in
Foxglove) and ``--video`` ``OUT/videos/<method>_trial<k>.mp4`` (chase view with the tau
map inset); both need the extra ``record`` (see :mod:`scripts.recording`).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from common.defaults import LETHAL_TAU
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.pool import add_parallel_arguments

PAPER_NAV = {
    "offline": {"success": "5/5", "e_bad_pct": 3.13, "path_length_m": 23.75},
    "clp": {"success": "5/5", "e_bad_pct": 2.76, "path_length_m": 24.53},
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in name or scenario YAML path")
    parser.add_argument(
        "--methods",
        default="offline,clp,naive,oracle",
        help="comma-separated subset of offline,clp,replay,naive,oracle",
    )
    parser.add_argument("--model", default=None, help="model.pt of a `go2trav train` run (learned methods)")
    parser.add_argument("--trials", type=int, default=5, help="trials per method")
    parser.add_argument("--seed", type=int, default=0, help="seed of the start jitter and the learners")
    add_parallel_arguments(parser, "trials")
    add_trial_loop_arguments(parser)
    parser.add_argument(
        "--keep-going",
        action="store_true",
        help="exit 0 even when a trial crashed (default: every trial is still run and "
        "recorded, then the command exits 1 and prints the first error)",
    )
    parser.add_argument(
        "--record",
        choices=("mcap",),
        default=None,
        help="write a ROS 2 MCAP recording per trial into OUT/recordings (extra `record`)",
    )
    parser.add_argument(
        "--video", action="store_true", help="write a chase-view mp4 per trial into OUT/videos (extra `record`)"
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--out", required=True, help="output folder")


def add_trial_loop_arguments(parser: argparse.ArgumentParser) -> None:
    """The per-trial flags `trials` and `campaign` share: time limit, start jitter, fusion weights, lethal tau."""
    parser.add_argument("--max-time", type=float, default=180.0, help="time limit per trial, sim s")
    parser.add_argument(
        "--start-jitter",
        type=float,
        nargs=2,
        default=(0.05, 0.05),
        metavar=("M", "RAD"),
        help="uniform start perturbation per trial (m, rad); 0 0 for identical starts",
    )
    parser.add_argument(
        "--weights",
        default="slip",
        help="fusion weights of the learned methods' tau: preset (sim, real, slip) or five "
        "numbers. Default slip: in this simulation the traction index is higher on "
        "slippery ground, so the paper's w_sim (slip + traction) cancels the slip "
        "contrast and the robot crosses the ice; 'sim' gives the paper's setting",
    )
    parser.add_argument(
        "--lethal-tau",
        type=float,
        default=LETHAL_TAU,
        help="planning: tau below this is lethal (0 disables learned lethal cells)",
    )
    from scripts.map_cmd import add_fusion_arguments

    add_fusion_arguments(parser)


def _check_record_extra(record: tuple[str, ...]) -> None:
    """Refuse --record / --video up front, with the extra to install, when its packages are missing."""
    import importlib.util

    from scripts.errors import UserError

    need = {"mcap": ("mcap", "mcap_ros2"), "video": ("imageio", "imageio_ffmpeg")}
    missing = [m for r in record for m in need[r] if importlib.util.find_spec(m) is None]
    if missing:
        flag = "--record mcap" if "mcap" in record else "--video"
        raise UserError(f"{flag} needs {', '.join(missing)}: pip install 'go2-traversability[record]'")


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


def _stats(values: list[float]) -> dict:
    import numpy as np

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"mean": None, "std": None, "ci95": None}
    sd = float(v.std(ddof=1)) if v.size > 1 else 0.0
    half = 1.959964 * sd / math.sqrt(v.size) if v.size > 1 else 0.0
    return {"mean": float(v.mean()), "std": sd, "ci95": [float(v.mean() - half), float(v.mean() + half)]}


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
    return "n/a" if v["mean"] is None else f"{v['mean']:.{digits}f} ± {v['std']:.{digits}f}"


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
        "(the paper's 'steps taken in unfavourable regions'). Mean ± sample std over trials.",
    ]
    errs = {m: s["errors"] for m, s in summary.items() if s["errors"]}
    if errs:
        lines += ["", "## Crashed trials", ""] + [f"- {m}: {e}" for m, es in errs.items() for e in es]
    return "\n".join(lines) + "\n"


def paths_figure(results: list[dict], world_textures, ground_truth):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    gt = ground_truth
    scn = gt.scenario
    colours = np.array([world_textures[n].reshape(-1, 3).mean(0) / 255.0 for n in gt.surface_names])
    fig, ax = plt.subplots(figsize=(9, 9 * scn.size[1] / scn.size[0] + 0.5))
    ax.imshow(
        np.transpose(colours[gt.labels], (1, 0, 2)), origin="lower", extent=(0, scn.size[0], 0, scn.size[1]), alpha=0.8
    )
    cmap = plt.get_cmap("tab10")
    styles = ("-", "--", ":", "-.")
    methods = sorted({r["method"] for r in results})
    for i, m in enumerate(methods):  # distinct dashes: identical paths (e.g. clp = offline) stay visible
        for j, r in enumerate(x for x in results if x["method"] == m and x.get("trajectory")):
            tr = np.asarray(r["trajectory"])
            ax.plot(
                tr[:, 0],
                tr[:, 1],
                color=cmap(i),
                ls=styles[i % len(styles)],
                lw=1.6 - 0.25 * (i % 3),
                alpha=0.85,
                label=m if j == 0 else None,
            )
    ax.plot(*scn.start[:2], "o", color="green", ms=8, mec="k")
    ax.plot(*scn.goal[:2], "*", color="red", ms=14, mec="k")
    ax.legend(loc="upper right", fontsize=8)
    ax.set(xlabel="x (m)", ylabel="y (m)", title=f"{scn.name}: paths of every trial")
    return fig


def _run_all(specs, workers: int, backend: str, on_result):
    from scripts.closed_loop import run_trial
    from scripts.pool import run_tasks

    run_tasks(run_trial, specs, workers, backend, on_result)


def run_trials(
    scenario_arg: str | None = None,
    methods: list[str] | None = None,
    n_trials: int | None = None,
    seed: int | None = None,
    model: str | None = None,
    out: Path | None = None,
    workers: int | None = None,
    backend: str | None = None,
    max_time_s: float | None = None,
    start_jitter: tuple[float, float] | None = None,
    progress: bool = True,
    weights: tuple[float, ...] | None = None,
    lethal_tau: float | None = None,
    experiment=None,
    record: tuple[str, ...] = (),
) -> dict:
    """Run the sweep and write every output; returns the summary.

    ``experiment`` (a :class:`scripts.config.ExperimentConfig`, default: all defaults) holds every
    setting; the other arguments, where given, override its keys. ``record`` holds ``"mcap"``
    and/or ``"video"`` (one recording per trial under ``out``, see :mod:`scripts.recording`)."""
    from tqdm import tqdm

    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world
    from scripts.closed_loop import LEARNED, TrialSpec
    from scripts.config import ExperimentConfig, override
    from scripts.io import save_figure_atomic, write_json_atomic, write_text_atomic

    given = {
        "scenario": scenario_arg,
        "seed": seed,
        "trials.methods": methods,
        "trials.trials": n_trials,
        "trials.model": model,
        "trials.workers": workers,
        "trials.backend": backend,
        "trials.max_time_s": max_time_s,
        "map.weights": weights,
        "costmap.lethal_tau": lethal_tau,
    }
    if start_jitter is not None:
        given.update({"trials.start_jitter_m": start_jitter[0], "trials.start_jitter_rad": start_jitter[1]})
    exp = override(
        experiment if experiment is not None else ExperimentConfig(), {k: v for k, v in given.items() if v is not None}
    )
    tc = exp.trials
    methods, n_trials, seed, weights = list(tc.methods), tc.trials, exp.seed, exp.map.weights
    scenario = load_scenario(exp.scenario)
    out = Path(out)
    specs = [
        TrialSpec(
            m,
            k,
            tc.model if m in LEARNED else None,
            exp,
            record=tuple(record),
            record_dir=str(out.resolve()) if record else None,
        )
        for m in methods
        for k in range(n_trials)
    ]
    out.mkdir(parents=True, exist_ok=True)
    jsonl = out / "trials.jsonl"
    jsonl.write_text("")
    results: list[dict] = []
    taus: dict[str, object] = {}
    bar = tqdm(total=len(specs), unit="trial", desc="trials", disable=None if progress else True)

    def on_result(r: dict) -> None:
        tau = r.pop("_tau", None)
        if tau is not None and r["trial"] == 0:
            taus[r["method"]] = tau
        results.append(r)
        with jsonl.open("a") as fh:
            fh.write(json.dumps({k: v for k, v in r.items() if k != "traceback"}) + "\n")
        bar.update(1)
        bar.set_postfix_str(f"{r['method']}#{r['trial']}: {r.get('reason')}")

    try:
        _run_all(specs, tc.workers, tc.backend, on_result)
    finally:
        bar.close()
    results.sort(key=lambda r: (methods.index(r["method"]), r["trial"]))
    summary = {
        "scenario": scenario.name,
        "trials_per_method": n_trials,
        "seed": seed,
        "weights": list(weights) if weights is not None else None,
        "lethal_tau": exp.costmap.lethal_tau,
        "methods": summarise(results, methods),
    }
    write_json_atomic(out / "summary.json", summary)
    write_text_atomic(out / "report.md", report_markdown(summary["methods"], scenario.name, n_trials, weights))
    with build_world(scenario) as world:
        save_figure_atomic(paths_figure(results, world.textures, world.ground_truth), out / "paths.png")
    _tau_figures(taus, out)
    return summary


def _tau_figures(taus: dict, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from scripts.io import save_figure_atomic

    for method, tau in taus.items():
        t = np.asarray(tau)
        fig, ax = plt.subplots(figsize=(8, 6))
        cmap = plt.get_cmap("RdYlGn").copy()
        cmap.set_bad((0.75, 0.75, 0.75))
        im = ax.imshow(
            np.ma.masked_invalid(t.T),
            origin="lower",
            cmap=cmap,
            vmin=0,
            vmax=1,
            extent=(0, t.shape[0] * 0.1, 0, t.shape[1] * 0.1),
        )
        fig.colorbar(im, ax=ax, label="tau (grey: unknown)")
        ax.set(xlabel="x (m)", ylabel="y (m)", title=f"final tau map: {method}")
        save_figure_atomic(fig, out / f"tau_{method}.png")


def _methods(text: str) -> tuple[str, ...]:
    return tuple(m.strip() for m in text.split(",") if m.strip())


def _weights(text):
    from scripts.errors import parse_weights_arg

    return parse_weights_arg(text) if isinstance(text, str) else tuple(text)


#: flag dest -> (experiment-tree key(s), converter): `--config` YAML and these flags set the same keys
CONFIG_BINDINGS = {
    "scenario": ("scenario", None),
    "seed": ("seed", None),
    "methods": ("trials.methods", _methods),
    "trials": ("trials.trials", None),
    "model": ("trials.model", None),
    "workers": ("trials.workers", None),
    "backend": ("trials.backend", None),
    "max_time": ("trials.max_time_s", None),
    "start_jitter": (("trials.start_jitter_m", "trials.start_jitter_rad"), None),
    "weights": ("map.weights", _weights),
    "lethal_tau": ("costmap.lethal_tau", None),
    "fusion": ("map.temporal", None),
}


def run(args: argparse.Namespace) -> int:
    from scripts.closed_loop import LEARNED, METHODS
    from scripts.config import ExperimentConfig, override
    from scripts.errors import UserError, load_scenario_arg

    exp = getattr(args, "experiment", None) or ExperimentConfig()
    tc = exp.trials
    methods = list(tc.methods)
    bad = [m for m in methods if m not in METHODS]
    if bad or not methods:
        raise UserError(f"--methods {','.join(methods)!r}: unknown {bad}; choose from {list(METHODS)}")
    if any(m in LEARNED for m in methods):
        if not tc.model or not Path(tc.model).is_file():
            raise UserError(
                f"--model {tc.model!r} does not exist; methods {sorted(set(methods) & set(LEARNED))} "
                "need a model.pt from `go2trav train`"
            )
    if tc.trials < 1 or tc.workers < 1:
        raise UserError(f"--trials and --workers must be >= 1, got {tc.trials} and {tc.workers}")
    load_scenario_arg(exp.scenario)
    if tc.model:
        exp = override(exp, {"trials.model": str(Path(tc.model).resolve())})
    record = (("mcap",) if args.record == "mcap" else ()) + (("video",) if args.video else ())
    _check_record_extra(record)
    args.experiment = exp  # what config.yaml records
    summary = run_trials(out=Path(args.out), experiment=exp, record=record)
    for m, s in summary["methods"].items():
        e = s["e_bad_pct"]["mean"]
        print(
            f"{m:>8s}: success {s['successes']}/{s['trials']}, E_bad "
            f"{'n/a' if e is None else f'{e:.2f} %'}, L {s['path_length_m']['mean']}"
        )
    extra = (", recordings/*.mcap" if "mcap" in record else "") + (", videos/*.mp4" if "video" in record else "")
    print(f"wrote {args.out}/trials.jsonl, summary.json, report.md, paths.png, config.yaml{extra}")
    crashed = [(m, e) for m, s in summary["methods"].items() for e in s["errors"]]
    if crashed and not args.keep_going:
        print(
            f"go2trav trials: error: {len(crashed)} trial(s) crashed (recorded in trials.jsonl); first, "
            f"{crashed[0][0]}: {crashed[0][1]} (--keep-going exits 0 anyway)",
            file=sys.stderr,
        )
        return 1
    return 0
