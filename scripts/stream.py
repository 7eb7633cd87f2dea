"""Continual-learning stream benchmark: CL-P vs Replay vs naive (paper Table II, Fig. 2).

Reads one recorded contact stream (ShardWriter shards) laid out as

    DATA/initial/   floor contacts the initial model is fitted on (fit + model selection)
    DATA/anchor/    floor contacts held out from fitting, selection, replay and the lr
                    calibration: the gate's anchor, a walk of its own (optional: without it,
                    a grouped --anchor-fraction of DATA/initial; >= min_anchor contacts)
    DATA/stream/    the ordered stream through the new surfaces (phases = surface runs)
    DATA/test/      independent test contacts of every surface, reporting only

Surface names come from each sample's ground-truth ``surface`` meta and are used for
phases and reporting only, never as a training input. Writes OUT/summary.json,
OUT/report.md, OUT/fig2_anchor_nll*.png, OUT/runs.json and per-run event logs under
OUT/events/. ``--synthetic`` first writes a synthetic stream (Gaussian surface clusters)
to OUT/data and uses it. With none of ``--data``, ``--recording`` and ``--synthetic``, the
stream is recorded in ``--scenario`` (default ``stream``) into OUT/data first, once: a
floor walk, an anchor floor walk, one walk per new surface in order, and one test walk per
surface (``scripts.stream_record``), and reused when OUT/data already holds it. With ``--data``
from such a recording, the scenario is the one DATA/recording.json names (a ``--scenario``
that contradicts it is refused). The
candidate lr is calibrated on DATA/initial's fit / model-selection split before the
stream (``traversability.continual.lr_calibration``) unless ``--lr`` is given.
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

from scripts.argcheck import parse_order, parse_seeds
from scripts.argcheck_commands import DEFAULT_STREAM_SCENARIO, stream_scenario
from scripts.errors import UserError

LAYOUT = ("initial", "anchor", "stream", "test")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default=None,
        help=f"scenario the stream is recorded in, or was (--data: default the one DATA/recording.json names; "
        f"else {DEFAULT_STREAM_SCENARIO})",
    )
    parser.add_argument("--seeds", default="42-46", help="optimisation seeds: '42-46' or '42,43'")
    parser.add_argument("--out", required=True, type=Path, help="run folder for the results")
    parser.add_argument(
        "--data", type=Path, default=None, help="recorded shards: DATA/{initial,anchor,stream,test}/shard_*.npz"
    )
    parser.add_argument("--synthetic", action="store_true", help="write and use a synthetic stream in OUT/data")
    parser.add_argument(
        "--recording",
        type=Path,
        default=None,
        help="one mixed recording (e.g. a `collect` run's shards) split by surface into the "
        "layout above (time blocks; see scripts.experiments.stream_study.split_recording)",
    )
    parser.add_argument("--initial-surface", default="floor", help="surface of the initial model (--recording)")
    parser.add_argument("--order", default=None, help="comma list: stream order of the new surfaces (--recording)")
    parser.add_argument("--quick", action="store_true", help="short recording (smoke runs); the full initial fit")
    parser.add_argument("--no-progress", action="store_true", help="hide the initial fit's progress bar")
    parser.add_argument("--stream-orders", type=int, default=1, help="repeat over this many surface orders (>= 1)")
    parser.add_argument("--lr", type=float, default=None, help="candidate lr instead of the calibrated one")
    parser.add_argument("--methods", default="clp,replay,naive", help="comma list of clp, replay, naive")
    parser.add_argument(
        "--indicators",
        default="all",
        help="indicators in the standardised MAE: 'all', 'sim' (slip, traction) or a comma list",
    )
    parser.add_argument("--config", type=Path, default=None, help="YAML of StreamStudyConfig overrides")
    parser.add_argument(
        "--anchor-fraction",
        type=float,
        default=0.2,
        help="share of DATA/initial held out as anchor when DATA/anchor is absent",
    )


def load_stream_data(data: Path, anchor_fraction: float = 0.2):
    """The four parts of the layout above; test contacts split by their surface meta."""
    import numpy as np

    from traversability.learning.dataset import grouped_split, load_samples

    needed = [p for p in LAYOUT if p != "anchor" or (data / "anchor").is_dir()]
    missing = [p for p in needed if not (data / p).is_dir()]
    if missing:
        raise UserError(f"--data {data}: missing folder(s) {missing}; expected {', '.join(LAYOUT)}")
    try:
        parts = {p: load_samples(data / p) for p in needed}
    except (FileNotFoundError, ValueError) as exc:
        raise UserError(f"--data {data}: {exc}") from None
    if "anchor" not in parts:
        if not 0.0 < anchor_fraction < 1.0:
            raise UserError(f"--anchor-fraction must lie in (0, 1), got {anchor_fraction}")
        fit_idx, anc_idx, _ = grouped_split(parts["initial"], (1.0 - anchor_fraction, anchor_fraction, 0.0), seed=0)
        parts["anchor"], parts["initial"] = parts["initial"][anc_idx], parts["initial"][fit_idx]
    test = parts.pop("test")
    surf = test.surface.astype(str)
    tests = {str(s): test[np.flatnonzero(surf == s)] for s in dict.fromkeys(surf)}
    return parts["initial"], parts["anchor"], parts["stream"], tests


def _write_synthetic(out: Path, seed: int = 0) -> Path:
    from scripts.experiments.synthetic_stream import make_study_sets
    from traversability.learning.dataset import ShardWriter

    sets = make_study_sets(seed=seed)
    root = out / "data"
    for name in LAYOUT:
        folder = root / name
        if folder.is_dir():
            for p in folder.glob("shard_*.npz"):
                p.unlink()
        parts = list(sets["tests"].values()) if name == "test" else [sets[name]]
        with ShardWriter(folder) as w:
            for s in parts:
                for i in range(len(s)):
                    w.append(
                        s.X[i], s.Y[i], s.C[i], s.session_id[i], s.stamp_s[i], s.foot[i], s.x[i], s.y[i], s.surface[i]
                    )
    return root


def _record(args, out: Path) -> Path:
    """Record the stream in --scenario (initial floor walk, ordered stream, test walks) under OUT/data."""
    from scripts.config import experiment_contacts, experiment_controller
    from scripts.errors import load_scenario_arg
    from scripts.stream_record import record_stream, recording_key, stream_order

    scenario = load_scenario_arg(args.scenario)
    order = parse_order(args.order)
    try:
        order = stream_order(scenario, args.initial_surface, order)
    except ValueError as exc:
        flag = "--initial-surface" if args.initial_surface not in scenario.surfaces else "--order"
        raise UserError(f"{flag}: {exc}") from None
    out.mkdir(parents=True, exist_ok=True)  # after the checks: bad input writes nothing
    minutes = (1.0, 1.0, 0.5, 1.0) if args.quick else (4.0, 3.0, 1.5, 3.0)  # initial, phase, test, anchor
    data = out / "data"
    controller, contacts = experiment_controller(args), experiment_contacts(args)
    key = recording_key(
        scenario, args.initial_surface, order, minutes, seed=0, controller=controller, contacts=contacts
    )
    if data.exists():
        old_key = None
        try:
            old_key = json.loads((data / "recording.json").read_text()).get("key")
        except (OSError, ValueError):  # no recording.json: a recording that was interrupted
            pass
        if old_key is not None and old_key == key:
            print(f"[stream] reusing the recording in {data} (key {key})")
            return data
        stale = data.with_name("data.stale")
        if stale.exists():
            shutil.rmtree(stale)
        data.rename(stale)  # never record into a folder that holds shards: they would be added to
        why = (
            f"was made with other code, scenario or settings (key {old_key}, now {key})"
            if old_key is not None
            else "is unfinished (no recording.json: an interrupted run)"
        )
        print(f"[stream] the recording in {data} {why}: moved to {stale}, recording anew")
    counts = record_stream(
        scenario, data, args.initial_surface, order, *minutes, seed=0, controller=controller, contacts=contacts
    )
    print(f"[stream] recorded {counts} into {data}")
    return data


def _study_config(args, seeds):
    from scripts.experiments.stream_study import StreamStudyConfig
    from traversability.contacts.indicators import INDICATORS, INFORMATIVE_SIM

    base: dict = {}
    if args.config is not None:
        import yaml

        try:
            base = yaml.safe_load(args.config.read_text()) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise UserError(f"--config {args.config}: {exc}") from None
    ind = {"all": INDICATORS, "sim": INFORMATIVE_SIM}.get(
        args.indicators, tuple(s.strip() for s in args.indicators.split(","))
    )
    base.update(
        methods=tuple(m.strip() for m in args.methods.split(",") if m.strip()), seeds=tuple(seeds), eval_indicators=ind
    )
    try:
        cfg = StreamStudyConfig.from_dict(base)
    except (TypeError, ValueError) as exc:
        raise UserError(str(exc)) from None
    exp = getattr(args, "experiment", None)  # the experiment tree (--config with its `continual:` section)
    if exp is not None and "continual" not in base:
        from dataclasses import replace

        cfg = replace(cfg, continual=exp.continual)  # one ContinualConfig source, as in `trials`
    return cfg


def _load_parts(args, out: Path):
    """(initial, anchor, stream, tests, data source) from --recording, --data, --synthetic or a new recording."""
    data = args.data
    if data is None and not args.synthetic and args.recording is None:
        data = _record(args, out)
    if args.recording is not None:
        from scripts.experiments.stream_study import split_recording
        from traversability.learning.dataset import load_samples

        try:
            order = parse_order(args.order)
            parts = split_recording(load_samples(args.recording), args.initial_surface, order)
        except (FileNotFoundError, ValueError) as exc:
            raise UserError(f"--recording {args.recording}: {exc}") from None
        return (*parts, args.recording)
    if data is None:
        data = _write_synthetic(out)
    return (*load_stream_data(Path(data), args.anchor_fraction), data)


def run(args: argparse.Namespace) -> int:
    seeds = list(parse_seeds(args.seeds))  # checked by scripts.argcheck before the run
    args.scenario = stream_scenario(args)  # --scenario, or the one --data was recorded in
    out: Path = args.out
    if sum(x is not None and x is not False for x in (args.data, args.recording, args.synthetic or None)) > 1:
        raise UserError("give only one of --data, --recording and --synthetic")
    if args.stream_orders < 1:
        raise UserError(f"--stream-orders must be >= 1, got {args.stream_orders}")
    if args.lr is not None and not args.lr > 0:
        raise UserError(f"--lr must be > 0, got {args.lr}")
    import numpy as np
    import torch

    torch.set_num_threads(1)
    from dataclasses import asdict, replace

    from scripts.experiments.stream_figures import anchor_figure, candidate_figure
    from scripts.experiments.stream_report import (
        report_markdown,
        study_sections,
        target_check,
    )
    from scripts.experiments.stream_stats import bootstrap_table, target_shift
    from scripts.experiments.stream_study import (
        check_anchor,
        initial_split,
        reorder_stream,
        run_sensitivity,
        run_stream_study,
        stream_orders,
        stream_phases,
        summarise,
        train_initial_model,
    )
    from scripts.io import save_figure_atomic, write_json_atomic, write_text_atomic
    from traversability.continual.lr_calibration import (
        CalibrationError,
        calibrated_config,
        choose_optimizer,
        optimizer_table,
    )
    from traversability.learning.training import FitError

    cfg = _study_config(args, seeds)
    initial, anchor, stream, tests, data = _load_parts(args, out)
    try:
        check_anchor(anchor, cfg)
        orders = stream_orders(stream, args.stream_orders)
    except ValueError as exc:
        raise UserError(f"{data}: {exc}") from None
    t0 = time.perf_counter()
    try:
        model = train_initial_model(initial, cfg, progress=not args.no_progress)
    except FitError as exc:
        raise UserError(f"init_train: the floor model's fit failed: {exc}") from None
    fit_idx, sel_idx = initial_split(initial, cfg)
    try:  # the floor fit / model-selection split only: never the anchor, the tests or the stream
        continual, calibration = calibrated_config(model, initial[fit_idx], initial[sel_idx], cfg.continual, lr=args.lr)
    except CalibrationError as exc:
        raise UserError(str(exc)) from None
    if cfg.optimizer_table and args.lr is None:  # the optimiser rule, recomputed on this run's floor data
        table = optimizer_table(model, initial[fit_idx], initial[sel_idx], cfg.continual, calibration=calibration)
        calibration = replace(calibration, optimizer_table=tuple(table))
    cfg = replace(cfg, continual=continual)
    print(
        f"[stream] candidate optimiser {continual.optimizer}, lr {continual.lr:g} "
        f"({'--lr' if args.lr is not None else 'calibrated'}; "
        f"median null change per lr {calibration.per_lr_median_change})",
        flush=True,
    )
    out.mkdir(parents=True, exist_ok=True)
    results, figures = [], []
    for k, order in enumerate(orders):
        s = reorder_stream(stream, order)
        try:
            res = run_stream_study(
                initial,
                anchor,
                s,
                tests,
                cfg,
                initial_model=model,
                event_dir=out / "events" / f"order{k}",
                progress=lambda msg, k=k: print(f"[stream] order {k}: {msg}", flush=True),
            )
        except ValueError as exc:
            raise UserError(str(exc)) from None
        name = "fig2_anchor_nll.png" if k == 0 else f"fig2_anchor_nll_order{k}.png"
        save_figure_atomic(anchor_figure(res, title=" -> ".join(order)), out / name)
        results.append(res)
        figures.append(name)
    all_runs = [r for res in results for r in res["runs"]]
    pooled_ci = bootstrap_table(all_runs, cfg.methods, n_boot=cfg.n_boot)
    save_figure_atomic(candidate_figure(all_runs, cfg.continual.rho_max), out / "candidate_delta_anchor.png")
    sens_seeds = seeds[:1] if args.quick else seeds  # --quick: the sensitivity table on one seed
    sensitivity = (
        run_sensitivity(
            model,
            initial,
            anchor,
            stream,
            tests,
            replace(cfg, seeds=tuple(sens_seeds)),
            progress=lambda msg: print(f"[stream] sensitivity {msg}", flush=True),
        )
        if cfg.sensitivity_lrs
        else []
    )
    wall = time.perf_counter() - t0
    shift = target_shift(initial, {p.surface: stream[np.arange(p.start, p.end)] for p in stream_phases(stream)})
    keep = ("promoted", "gate_rejected", "recent_rejected")
    fmt = lambda summ: {
        m: {**{kk: v for kk, v in row.items()}, **{kk: int(row[kk]) for kk in keep}} for m, row in summ.items()
    }
    pooled = summarise(all_runs, cfg.methods)
    summary = {
        "methods": fmt(results[0]["summary"]),
        "seeds": seeds,
        "order": results[0]["order"],
        "target": target_check(results[0]["summary"], results[0]["ci"]),
        "scenario": args.scenario,
        "data": str(data),
        "n_stream": len(stream),
        "n_anchor": len(anchor),
        "wall_s": round(wall, 1),
        "calibration": {
            **calibration.to_dict(),
            "optimizer_rule_choice": choose_optimizer(list(calibration.optimizer_table)),
        },
        "target_shift_floor_std": shift,
        "all_orders": {"methods": pooled, "ci": pooled_ci, "target": target_check(pooled, pooled_ci)},
        "orders": [
            {
                "order": r["order"],
                "methods": fmt(r["summary"]),
                "ci": r["ci"],
                "target": target_check(r["summary"], r["ci"]),
            }
            for r in results
        ],
        "sensitivity": sensitivity,
        "sensitivity_seeds": sens_seeds,
        "config": asdict(cfg),
    }
    write_json_atomic(out / "summary.json", summary)
    write_json_atomic(
        out / "runs.json",
        [
            {
                **{k: v for k, v in res.items() if k != "initial_model"},
                "runs": [{k: v for k, v in r.items() if k != "contacts"} for r in res["runs"]],
            }
            for res in results
        ],
    )
    header = {
        "scenario": args.scenario,
        "data": str(data),
        "seeds": seeds,
        "initial set": len(initial),
        "anchor set": len(anchor),
        "stream": len(stream),
        "tests": {str(s): len(t) for s, t in tests.items()},
        "indicators": list(cfg.eval_indicators),
        "candidate optimiser": continual.optimizer,
        "candidate lr": f"{continual.lr:g} ("
        + ("--lr override; calibration not run" if args.lr is not None else "calibrated")
        + ")",
        "wall time (s)": round(wall, 1),
    }
    extra = study_sections(summary, "candidate_delta_anchor.png")
    write_text_atomic(out / "report.md", report_markdown(results, header, figures, extra))
    print(
        f"[stream] wrote {out / 'summary.json'}, {out / 'report.md'} and {len(figures) + 1} figure(s) in {wall:.0f} s"
    )
    return 0
