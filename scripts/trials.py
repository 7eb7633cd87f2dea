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

The summary statistics and ``report.md`` live in :mod:`scripts.trials_report`, the figures in
:mod:`scripts.trials_figures`; their public names are re-exported here.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from common.defaults import LETHAL_TAU
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.pool import add_parallel_arguments
from scripts.trials_figures import _tau_figures, paths_figure
from scripts.trials_report import PAPER_NAV, report_markdown, summarise, wilson_ci95  # noqa: F401  (re-exported)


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


def _methods(text: str) -> tuple[str, ...]:
    from scripts.argcheck_commands import parse_methods

    return parse_methods(text)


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
    from scripts.closed_loop import LEARNED
    from scripts.config import ExperimentConfig, override
    from scripts.errors import UserError, load_scenario_arg

    exp = getattr(args, "experiment", None) or ExperimentConfig()
    tc = exp.trials
    methods = list(tc.methods)  # known and distinct: TrialsConfig checks them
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
