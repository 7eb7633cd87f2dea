"""Can CL-P learn a surface it never saw, from the acquisition its anchor comes from?

``python -m scripts.experiments.held_out_surface --train RUN --surface sand --out DIR``

A control for the navigation campaign on ``novel_sim`` (README, "Navigation after
adaptation"), where every CL-P candidate fails the anchor test. It takes one ``go2trav
train`` run and removes one surface from it, so that everything else is as in the trained
model's own data (same world, same walk, same speed):

1. **Initial model:** fitted on the run's fit split without the held-out surface, selected
   on its model-selection split without it (the run's own regressor and train settings, from its report.json).
2. **Candidate lr:** the null-candidate rule of
   :mod:`traversability.continual.lr_calibration` on those two splits only.
3. **Anchor:** the run's test split without the held-out surface (never in gradients).
4. **Stream:** the held-out surface's contacts of the fit and model-selection splits, in
   time order, fed once to each method and seed (:func:`scripts.experiments.stream_study.run_one`),
   with the initial fit split replayed beside the online memory, as in ``trials`` and
   ``campaign`` (without it a pure new-surface stream replays only itself).
5. **Figures** (Table II's, Sec. IV-C): Adapt = % fall of the held-out surface's test sMAE
   (its test-split contacts), Lab = % change of the other surfaces' test sMAE, Anchor = %
   change of J_anc; promotions and gate rejections; and the initial model's mean predicted
   planar slip on the held-out surface's test contacts, against the measured one.

Writes ``DIR/summary.json`` (settings, calibration, per-seed runs, Table II summary),
``DIR/report.md``, ``DIR/config.yaml`` and ``DIR/platform.json``. Bad input (unknown surface, a run folder without
its split, a malformed --seeds) gets one line and exit 2, with nothing written.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Sequence

import numpy as np

from scripts.errors import UserError, run_entry_point
from scripts.platform_info import write_platform_record


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m scripts.experiments.held_out_surface", description=__doc__.split("\n")[0]
    )
    p.add_argument("--train", required=True, help="a `go2trav train` run folder (model.pt, split.npz, report.json)")
    p.add_argument("--surface", required=True, help="the surface to hold out (one of the run's data)")
    p.add_argument("--methods", default="clp,replay", help="continual variants, comma-separated")
    p.add_argument("--seeds", default="42-44", help="optimisation seeds, 'A-B' or 'A,B'")
    p.add_argument("--out", required=True, help="output folder")
    return p


def run(train_dir: Path, surface: str, methods: Sequence[str], seeds: Sequence[int], out: Path) -> dict:
    import yaml

    from scripts.experiments.stream_report import table_ii
    from scripts.experiments.stream_study import StreamStudyConfig, run_one, summarise
    from scripts.io import write_json_atomic, write_text_atomic
    from scripts.train import load_training_split
    from traversability.continual.lr_calibration import CalibrationError, calibrated_config
    from traversability.learning.regressor import RegressorConfig, TraversabilityModel
    from traversability.learning.training import FitError, TrainConfig, fit

    samples, tr, va, te = load_training_split(train_dir)
    names = sorted(set(samples.surface.tolist()))
    if surface not in names:
        raise UserError(f"--surface {surface!r}: the run's data holds {names}")
    others = [s for s in names if s != surface]
    if not others:
        raise UserError(f"--surface {surface!r}: the run's data holds no other surface to keep")
    cfg = json.loads((train_dir / "report.json").read_text()).get("config", {})  # the run's own settings
    reg_cfg, train_cfg = RegressorConfig.from_dict(cfg.get("regressor")), TrainConfig.from_dict(cfg.get("train"))
    held = samples.surface == surface

    # 1. initial model without the surface: the run's own fit / model-selection split
    fit_idx, sel_idx = tr[~held[tr]], va[~held[va]]
    model = TraversabilityModel.from_training_data(*samples[fit_idx].arrays, config=reg_cfg, seed=0)
    try:
        fit(model, samples[fit_idx], samples[sel_idx], train_cfg, seed=0, progress=False)
    except FitError as exc:
        raise UserError(f"{train_dir}/report.json's train config: the initial fit failed: {exc}") from None
    # 2. the candidate lr, by the null-candidate rule on those splits only
    study = StreamStudyConfig(methods=tuple(methods), seeds=tuple(seeds))
    try:
        continual, cal = calibrated_config(model, samples[fit_idx].arrays, samples[sel_idx].arrays, study.continual)
    except CalibrationError as exc:
        raise UserError(f"continual.lr_grid: {exc}") from None
    study = replace(study, continual=continual)
    # 3. anchor and test sets; 4. the stream: the surface's fit + selection contacts in time order
    anchor = samples[te[~held[te]]]
    tests = {s: samples[te[samples.surface[te] == s]] for s in [surface] + others}
    stream_idx = np.concatenate([tr[held[tr]], va[held[va]]])
    stream = samples[stream_idx[np.argsort(samples.stamp_s[stream_idx], kind="stable")]]
    runs = []
    with tempfile.TemporaryDirectory() as work:
        for m in methods:
            for s in seeds:
                r = run_one(model, anchor, stream, tests, m, s, study, Path(work), offline=samples[fit_idx])
                r.pop("contacts")
                runs.append(r)
    # 5. the initial model's predicted slip on the held-out surface, against the measured one
    slip = {
        "measured_mm": float(1e3 * np.nanmean(tests[surface].Y[:, 0])),
        "initial_mm": float(1e3 * model.predict(tests[surface].X).mean[:, 0].mean()),
    }
    summary = {
        "train_run": str(train_dir),
        "held_out_surface": surface,
        "kept_surfaces": others,
        "n": {"fit": len(fit_idx), "selection": len(sel_idx), "anchor": len(anchor), "stream": len(stream)},
        "calibration": cal.to_dict(),
        "slip_on_held_out_surface": slip,
        "summary": summarise(runs, methods),
        "runs": runs,
    }
    lines = [
        f"# Held-out surface `{surface}`: can CL-P learn it from the anchor's own acquisition?",
        "",
        f"Initial model fitted on `{train_dir}` without `{surface}` ({len(fit_idx)} fit, {len(sel_idx)} "
        f"selection contacts); anchor: its test split without `{surface}` ({len(anchor)}); stream: "
        f"{len(stream)} `{surface}` contacts of the fit and selection splits, in time order. Candidate "
        f"lr {continual.lr:g} ({continual.optimizer}, calibrated by the null-candidate rule). "
        f"Seeds {list(seeds)}; mean [min, max] over seeds.",
        "",
        *table_ii(summary["summary"], methods),
        "",
        f"Measured planar slip on `{surface}`'s test contacts: {slip['measured_mm']:.1f} mm; the initial "
        f"model predicts {slip['initial_mm']:.1f} mm.",
        "",
    ]
    out.mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "summary.json", summary)
    write_text_atomic(out / "report.md", "\n".join(lines) + "\n")
    write_text_atomic(out / "config.yaml", yaml.safe_dump(study.to_dict(), sort_keys=False))
    write_platform_record(out)
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    from scripts.argcheck import parse_seeds
    from traversability.continual.config import VARIANTS

    args = _parser().parse_args(argv)
    try:
        train_dir = Path(args.train)
        if not (train_dir / "split.npz").is_file() or not (train_dir / "report.json").is_file():
            raise UserError(f"--train {args.train!r}: not a `go2trav train` run folder (split.npz, report.json)")
        methods = [m.strip() for m in args.methods.split(",") if m.strip()]
        bad = [m for m in methods if m not in VARIANTS]
        if bad or not methods:
            raise UserError(f"--methods {args.methods!r}: choose from {', '.join(VARIANTS)}")
        summary = run(train_dir, args.surface, methods, parse_seeds(args.seeds), Path(args.out))
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for m, s in summary["summary"].items():
        print(
            f"{m}: adapt {s['adapt_pct']:.2f} %, lab {s['lab_pct']:.2f} %, anchor {s['anchor_nll_pct']:.2f} %, "
            f"promoted {s['promoted']} of {s['opportunities']}"
        )
    print(f"wrote {args.out}/summary.json, report.md, config.yaml, platform.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
