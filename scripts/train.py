"""Train the evidential regressor offline and report Table I (paper, Sec. III-C and IV-A).

Loads the shards under --data, splits them 70/15/15 with groups kept together (same
touchdown stamp or identical descriptor), trains with early stopping on validation NLL,
and writes into --out:

  model.pt          weights, frozen scalers, score percentiles and configuration
  report.json       per indicator {"mae", "r2", "c80", "nll", ...} on the test split
  report.md         the paper's Table I layout beside the paper's numbers
  reliability.png   nominal vs empirical coverage of the predictive Student-t
  scatter.png       predicted vs measured, per indicator
  distance.png      test MAE and mean epistemic variance per 0.5 m view-distance bin, per
                    surface (report.json "distance"; traversability/learning/distance_diagnosis.py)

Example::

    go2trav train --data runs/collect_paper_sim --out runs/train_sim --seed 0
"""

from __future__ import annotations

import argparse
from pathlib import Path

from scripts.errors import UserError

#: the paper's Table I: domain -> indicator -> (MAE, R^2, C80 %)
PAPER_TABLE_I: dict[str, dict[str, tuple[float, float, float]]] = {
    "sim": {"planar_slip_m": (0.0050, 0.3958, 82.11), "traction_index": (0.0711, 0.6037, 74.80)},
    "real": {
        "planar_slip_m": (0.0047, 0.4110, 80.21),
        "mean_normal_grf_n": (3.6191, 0.3470, 80.21),
        "traction_index": (0.0296, 0.5269, 82.81),
        "cost_of_transport": (0.235608, 0.3128, 85.42),
        "loading_rate_n_per_s": (321.605, 0.5908, 71.36),
    },
}
#: targets of the regressor issue: indicator -> minimum R^2 (sim), and C80 within 80 +- 5
R2_TARGETS = {"planar_slip_m": 0.40, "traction_index": 0.60}
MIN_SAMPLES = 30


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--data", required=True, nargs="+", help="folder(s) holding shard_NNNNNN.npz files")
    parser.add_argument("--out", required=True, help="run folder to write")
    parser.add_argument("--seed", type=int, default=0, help="seed of the split, initialisation and batches")
    parser.add_argument(
        "--config",
        default=None,
        help="YAML with optional sections 'regressor' (RegressorConfig) and 'train' (TrainConfig)",
    )
    parser.add_argument(
        "--domain",
        choices=("sim", "real"),
        default="sim",
        help="which of the paper's columns to compare with (sim: GRF, CoT, loading rate are marked not informative)",
    )
    parser.add_argument("--max-epochs", type=int, default=None, help="override train.max_epochs")
    parser.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument(
        "--drop-nonfinite",
        action="store_true",
        help="skip rows with a non-finite descriptor or indicator (default: refuse, naming the shard and row)",
    )


def _configs(args):
    import yaml

    from traversability.learning.regressor import RegressorConfig
    from traversability.learning.training import TrainConfig

    data = {}
    if args.config:
        path = Path(args.config)
        if not path.is_file():
            raise UserError(f"--config {path} does not exist")
        data = yaml.safe_load(path.read_text()) or {}
        unknown = sorted(set(data) - {"regressor", "train"})
        if unknown:
            raise UserError(f"--config {path}: unknown section(s) {unknown}; use 'regressor' and 'train'")
    try:
        reg = RegressorConfig.from_dict(data.get("regressor") or {})
        train = dict(data.get("train") or {})
        if args.max_epochs is not None:
            train["max_epochs"] = args.max_epochs
        return reg, TrainConfig.from_dict(train)
    except (TypeError, ValueError) as exc:
        raise UserError(f"--config {args.config}: {exc}" if args.config else str(exc)) from exc


def _markdown(report: dict, domain: str) -> str:
    from traversability.contacts.indicators import INDICATORS, INFORMATIVE_SIM, LABELS

    paper = PAPER_TABLE_I[domain]
    lines = [
        f"# Offline prediction on the held-out test split (Table I, {domain})",
        "",
        f"Samples: train {report['split']['train']}, validation {report['split']['val']}, "
        f"test {report['split']['test']}; best epoch {report['fit']['best_epoch']} of "
        f"{report['fit']['epochs_run']}; seed {report['seed']}.",
        "",
        "| Indicator (units) | MAE | R^2 | C80 | NLL | paper MAE | paper R^2 | paper C80 | note |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, label in zip(INDICATORS, LABELS):
        r = report["indicators"][name]
        p = paper.get(name)
        ref = "| ".join(f"{v:.4g} " for v in p[:2]) + f"| {p[2]:.2f}% " if p else "- | - | - "
        note = "" if domain == "real" or name in INFORMATIVE_SIM else "not informative in a rigid simulator"
        lines.append(f"| {label} | {r['mae']:.4g} | {r['r2']:.4f} | {r['c80']:.2f}% | {r['nll']:.3f} | {ref}| {note} |")
    lines += [
        "",
        "Targets (issue 6): "
        + "; ".join(
            f"{n} R^2 >= {t}: {'met' if report['indicators'][n]['r2'] >= t else 'NOT met'}"
            for n, t in R2_TARGETS.items()
        )
        + "; C80 within 80 +- 5 for "
        + ", ".join(
            f"{n}: {'met' if abs(report['indicators'][n]['c80'] - 80) <= 5 else 'NOT met'}" for n in R2_TARGETS
        ),
        "",
        "NLL: confidence-weighted NIG negative log-likelihood in standardised target units. "
        "MAE, R^2 and C80 count every test contact with c > 0 equally.",
        "",
    ]
    return "\n".join(lines)


def _distance_markdown(diag: dict) -> str:
    """The distance diagnosis of report.json as a Markdown table (planar slip and traction, all surfaces)."""
    if not diag.get("available"):
        return f"\n## By view distance\n\nNot available: {diag.get('reason')}.\n"
    rows = diag["groups"]["all"]
    lines = [
        "",
        f"## By view distance (test split, {diag['bin_m']} m bins, all surfaces; per surface in report.json)",
        "",
        "| distance (m) | n | slip MAE | slip epistemic var | traction MAE | traction epistemic var |",
        "| --- | --- | --- | --- | --- | --- |",
    ]

    def f(v):
        return "-" if v is None else f"{v:.4g}"

    for k, lo in enumerate(diag["bins_lo_m"]):
        s, t = rows["planar_slip_m"], rows["traction_index"]
        lines.append(
            f"| {lo:.1f}-{lo + diag['bin_m']:.1f} | {rows['count'][k]} | {f(s['mae'][k])} | "
            f"{f(s['epistemic_var'][k])} | {f(t['mae'][k])} | {f(t['epistemic_var'][k])} |"
        )
    lines += [
        "",
        f"Slip MAE, farthest over nearest bin with >= {diag['min_count']} samples: "
        f"{f(rows['planar_slip_m']['far_to_near_mae'])} (issue 21 asks <= 1.5).",
        "",
    ]
    return "\n".join(lines)


def _figures(out: Path, prediction, Y, C, curve) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from scripts.io import save_figure_atomic
    from traversability.contacts.indicators import INDICATORS, LABELS

    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot([0, 100], [0, 100], "k--", lw=1, label="ideal")
    for name, label in zip(INDICATORS, LABELS):
        ax.plot(curve["nominal"], curve[name], marker="o", ms=3, label=label)
    ax.set(
        xlabel="nominal coverage (%)",
        ylabel="empirical coverage (%)",
        title="Reliability (test split)",
        xlim=(0, 100),
        ylim=(0, 100),
    )
    ax.legend(fontsize=7)
    save_figure_atomic(fig, out / "reliability.png")

    fig, axes = plt.subplots(1, len(INDICATORS), figsize=(3.2 * len(INDICATORS), 3.2))
    for p, (ax, label) in enumerate(zip(axes, LABELS)):
        ok = (C[:, p] > 0) & np.isfinite(Y[:, p])
        y, m = Y[ok, p], prediction.mean[ok, p]
        ax.scatter(y, m, s=4, alpha=0.5)
        if ok.any():
            lo, hi = float(min(y.min(), m.min())), float(max(y.max(), m.max()))
            ax.plot([lo, hi], [lo, hi], "k--", lw=1)
        ax.set(xlabel="measured", ylabel="predicted", title=label)
    fig.tight_layout()
    save_figure_atomic(fig, out / "scatter.png")


def _npz_bytes(**arrays) -> bytes:
    import io

    import numpy as np

    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def with_model_inputs(samples, reg_cfg):
    """``samples`` whose X is the network input of ``reg_cfg`` (``model_inputs``: with
    ``regressor.distance_input`` the descriptors plus each row's ``view_distance_m``)."""
    import dataclasses

    from traversability.learning.regressor import model_inputs

    if not reg_cfg.distance_input:
        return samples
    return dataclasses.replace(samples, X=model_inputs(reg_cfg, samples.X, samples.view_distance_m))


def load_training_split(run_dir):
    """(samples, train_idx, val_idx, test_idx) of a `go2trav train` run folder; the samples' X is
    the input of the run's model (:func:`with_model_inputs`), so a continual learner's anchor and
    replay sets fit it."""
    import json

    import numpy as np

    from traversability.learning.dataset import load_samples_counted
    from traversability.learning.regressor import RegressorConfig

    run_dir = Path(run_dir)
    from scripts.closed_loop_methods import TRAIN_RUN_FILES

    for name in TRAIN_RUN_FILES:
        if not (run_dir / name).is_file():
            raise UserError(
                f"--model {run_dir / 'model.pt'}: its folder holds no {name}; the learned methods need "
                "the whole folder `go2trav train` wrote (an interrupted train, or a model.pt copied out?)"
            )
    report = json.loads((run_dir / "report.json").read_text())
    split = np.load(run_dir / "split.npz")
    samples = load_samples_counted(report["data"], drop_nonfinite=report.get("drop_nonfinite", False))[0]
    reg_cfg = RegressorConfig.from_dict(report.get("config", {}).get("regressor"))
    return with_model_inputs(samples, reg_cfg), split["train"], split["val"], split["test"]


def run(args: argparse.Namespace) -> int:
    import torch

    from scripts.io import save_figure_atomic, write_bytes_atomic, write_json_atomic, write_text_atomic
    from traversability.learning import metrics
    from traversability.learning.dataset import grouped_split, load_samples_counted
    from traversability.learning.distance_diagnosis import distance_diagnosis, distance_figure
    from traversability.learning.regressor import TraversabilityModel
    from traversability.learning.training import FitError, fit

    torch.set_num_threads(max(1, args.threads))
    reg_cfg, train_cfg = _configs(args)
    try:
        samples, dropped = load_samples_counted(args.data, drop_nonfinite=args.drop_nonfinite)
    except (FileNotFoundError, ValueError) as exc:
        raise UserError(f"--data: {exc}") from exc
    if dropped:
        print(f"--drop-nonfinite: skipped {dropped} non-finite rows of {dropped + len(samples)}")
    if len(samples) < MIN_SAMPLES:
        raise UserError(f"--data holds {len(samples)} samples; training needs at least {MIN_SAMPLES}")
    if samples.X.shape[1] != reg_cfg.descriptor_dim:
        plus = " and regressor.distance_input adds the view distance" if reg_cfg.distance_input else ""
        raise UserError(
            f"descriptors have {samples.X.shape[1]} dims but regressor.input_dim is {reg_cfg.input_dim}{plus}"
        )
    tr, va, te = grouped_split(samples, (0.7, 0.15, 0.15), seed=args.seed)  # on the descriptors alone
    try:
        samples = with_model_inputs(samples, reg_cfg)
    except ValueError as exc:
        raise UserError(f"--data: {exc}") from exc
    if min(len(tr), len(va), len(te)) == 0:
        raise UserError(
            f"the grouped split left an empty partition ({len(tr)}/{len(va)}/{len(te)}): "
            "too few distinct touchdown stamps"
        )
    train, val, test = samples[tr], samples[va], samples[te]
    try:
        model = TraversabilityModel.from_training_data(*train.arrays, config=reg_cfg, seed=args.seed)
    except ValueError as exc:
        raise UserError(f"cannot fit the scalers on the training split: {exc}") from exc
    try:
        result = fit(model, train, val, train_cfg, seed=args.seed, progress=not args.no_progress)
    except FitError as exc:
        raise UserError(f"{exc}; no model written to --out {args.out}") from None

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # the split travels with the model: the continual learner's anchor is the test split,
    # which took no part in fitting or model selection (paper, Sec. III-D)
    write_bytes_atomic(out / "split.npz", _npz_bytes(train=tr, val=va, test=te))
    pred = model.predict(test.X)
    per = metrics.evaluate(pred, test.Y, test.C, model.y_scaler.mean, model.y_scaler.std)
    report = {
        "data": [str(Path(d).resolve()) for d in args.data],
        "seed": args.seed,
        "domain": args.domain,
        "drop_nonfinite": args.drop_nonfinite,
        "nonfinite_dropped": dropped,
        "split": {"train": len(tr), "val": len(va), "test": len(te)},
        "fit": {
            "best_epoch": result.best_epoch,
            "best_val_nll": result.best_val_nll,
            "epochs_run": result.epochs_run,
            "stopped_early": result.stopped_early,
            "wall_s": round(result.wall_s, 2),
        },
        "config": {"regressor": reg_cfg.to_dict(), "train": train_cfg.to_dict()},
        "indicators": per,
        "paper": {k: {"mae": v[0], "r2": v[1], "c80": v[2]} for k, v in PAPER_TABLE_I[args.domain].items()},
        "history": result.history,
    }
    report["distance"] = distance_diagnosis(
        pred, test.Y, test.C, test.view_distance_m, test.surface, model.y_scaler.std
    )
    _figures(out, pred, test.Y, test.C, metrics.reliability_curve(pred, test.Y, test.C))
    write_json_atomic(out / "report.json", report)
    write_text_atomic(out / "report.md", _markdown(report, args.domain) + _distance_markdown(report["distance"]))
    save_figure_atomic(distance_figure(report["distance"]), out / "distance.png")
    model.save(out / "model.pt")  # last: a model.pt stands beside the split and report it needs
    for name, r in per.items():
        print(f"{name:>22s}: MAE {r['mae']:.4g}  R2 {r['r2']:.3f}  C80 {r['c80']:.1f}%  NLL {r['nll']:.3f}")
    slip = report["distance"].get("groups", {}).get("all", {}).get("planar_slip_m", {})
    if slip.get("far_to_near_mae") is not None:
        print(f"planar slip MAE, farthest / nearest populated distance bin: {slip['far_to_near_mae']:.2f}")
    print(f"wrote {out / 'model.pt'}, report.json, report.md, reliability.png, scatter.png, distance.png")
    return 0
