"""Continual acquisition and retention benchmark (paper, Sec. IV-C, Table II, Fig. 2).

One initial model is fitted on the first ("floor") surface only, with a grouped
train / model-selection split; the anchor set is a separate partition, never used for
fitting or selection. One recorded stream through the new surfaces, in a fixed order, is
replayed identically for every method (``clp``, ``replay``, ``naive``) and optimisation
seed, each run an ``inline`` :class:`~traversability.continual.learner.ContinualLearner` with a
real checkpoint. Independent test sets per surface are used for reporting only.

Per run (Sec. IV-C):

* adaptation: % reduction of a new surface's test standardised MAE from immediately
  before to immediately after its stream phase, averaged over the new surfaces;
* Lab degradation: % increase of the floor test standardised MAE, initial -> final;
* anchor NLL degradation: % change of the anchor NLL (the gate's J_anc), initial -> final;
* final macro MAE: mean of the final standardised MAEs over all test surfaces.

A test set's standardised MAE is the mean over ``eval_indicators`` of MAE / (training
target std of the initial model's frozen scaler), over entries with c > 0.
"""

from __future__ import annotations

import tempfile
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from common.config import ConfigMixin
from scripts.experiments.stream_split import (  # noqa: F401  (re-exported: the study's public names)
    Phase,
    reorder_stream,
    split_recording,
    stream_orders,
    stream_phases,
)
from traversability.contacts.indicators import INDICATORS
from traversability.continual.config import VARIANTS, ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.learning.dataset import SampleSet, grouped_split
from traversability.learning.metrics import standardised_mae
from traversability.learning.regressor import RegressorConfig, TraversabilityModel
from traversability.learning.training import TrainConfig, fit

#: summary fields per method, in report order
SUMMARY_FIELDS: tuple[str, ...] = (
    "adapt_pct",
    "lab_pct",
    "anchor_nll_pct",
    "final_macro_mae",
    "promoted",
    "gate_rejected",
    "recent_rejected",
)

#: the paper's Table II (hardware stream), for the report
PAPER_TABLE_II: dict[str, dict[str, float]] = {
    "clp": {
        "adapt_pct": 1.658,
        "lab_pct": 0.801,
        "anchor_nll_pct": 0.608,
        "final_macro_mae": 1.03711,
        "promoted": 53,
        "gate_rejected": 24,
        "recent_rejected": 3,
    },
    "replay": {
        "adapt_pct": 1.664,
        "lab_pct": 0.924,
        "anchor_nll_pct": 0.790,
        "final_macro_mae": 1.03633,
        "promoted": 70,
        "gate_rejected": 0,
        "recent_rejected": 10,
    },
}


@dataclass(frozen=True)
class StreamStudyConfig(ConfigMixin):
    """What to run; continual settings apply to every method (its ``variant`` is set per method)."""

    methods: tuple[str, ...] = VARIANTS
    seeds: tuple[int, ...] = (42, 43, 44, 45, 46)
    init_seed: int = 0
    init_val_fraction: float = 0.15
    init_train: TrainConfig = field(default_factory=TrainConfig)
    eval_indicators: tuple[str, ...] = INDICATORS
    continual: ContinualConfig = field(default_factory=ContinualConfig)
    #: fewest anchor contacts accepted (its bootstrap error must be small against rho_max)
    min_anchor: int = 300
    #: bootstrap resamples of the confidence intervals (over contacts, paired)
    n_boot: int = 1000
    #: learning rates of the sensitivity table (clp and replay, first order, the configured
    #: optimiser: decades around sgd's calibrated lr); () skips it
    sensitivity_lrs: tuple[float, ...] = (1e-2, 1e-3, 1e-4, 1e-5)
    #: recompute the optimiser x lr table of the optimiser rule on this run's floor data
    #: (:func:`traversability.continual.lr_calibration.optimizer_table`), for the report
    optimizer_table: bool = True
    #: hand the learners the initial floor fit split as offline data (replayed beside the online
    #: memory, Eq. paper_replay_set) and its model-selection split (refit candidates stop on it).
    #: The paper's study replays online contacts only (False); refit candidates
    #: (``continual.refit_every``) need it (README "Refit candidates in the stream study")
    replay_initial: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "sensitivity_lrs", tuple(float(v) for v in self.sensitivity_lrs))
        if int(self.min_anchor) < 1 or int(self.n_boot) < 1:
            raise ValueError(
                f"StreamStudyConfig.min_anchor and n_boot must be >= 1, got {self.min_anchor}, {self.n_boot}"
            )
        object.__setattr__(self, "methods", tuple(self.methods))
        object.__setattr__(self, "seeds", tuple(int(s) for s in self.seeds))
        object.__setattr__(self, "eval_indicators", tuple(self.eval_indicators))
        bad = [m for m in self.methods if m not in VARIANTS]
        if bad or not self.methods:
            raise ValueError(
                f"StreamStudyConfig.methods must be a non-empty subset of {list(VARIANTS)}, got {list(self.methods)}"
            )
        if not self.seeds:
            raise ValueError("StreamStudyConfig.seeds must not be empty")
        bad = [n for n in self.eval_indicators if n not in INDICATORS]
        if bad or not self.eval_indicators:
            raise ValueError(f"StreamStudyConfig.eval_indicators: unknown {bad}; choose from {list(INDICATORS)}")
        if not 0.0 < self.init_val_fraction < 1.0:
            raise ValueError(f"StreamStudyConfig.init_val_fraction must lie in (0, 1), got {self.init_val_fraction}")
        if self.continual.refit_every and not self.replay_initial:
            raise ValueError(
                f"StreamStudyConfig.continual.refit_every {self.continual.refit_every} needs replay_initial: true "
                "(refit candidates train on the initial floor fit split and stop on its model-selection split)"
            )


def initial_split(initial: SampleSet, config: StreamStudyConfig) -> tuple[np.ndarray, np.ndarray]:
    """(fit, model-selection) row indices of ``initial``: a grouped split, the same for fit and calibration."""
    v = config.init_val_fraction
    tr, va, _ = grouped_split(initial, (1.0 - v, v, 0.0), seed=config.init_seed)
    return tr, va


def check_anchor(anchor: SampleSet, config: StreamStudyConfig) -> None:
    """ValueError naming the size when the anchor has fewer than ``min_anchor`` contacts."""
    if len(anchor) < config.min_anchor:
        raise ValueError(f"the anchor holds {len(anchor)} contacts, fewer than min_anchor {config.min_anchor}")


def train_initial_model(
    initial: SampleSet, config: StreamStudyConfig, regressor: RegressorConfig | None = None, progress: bool = False
) -> TraversabilityModel:
    """Floor-only model: grouped split of ``initial`` into fit / model selection (anchor not involved)."""
    regressor = regressor or RegressorConfig(input_dim=initial.X.shape[1])
    tr, va = initial_split(initial, config)
    model = TraversabilityModel.from_training_data(*initial[tr].arrays, config=regressor, seed=config.init_seed)
    fit(model, initial[tr], initial[va], config.init_train, seed=config.init_seed, progress=progress)
    return model


def surface_smae(model: TraversabilityModel, test: SampleSet, indicators: Sequence[str]) -> float:
    """Mean standardised MAE over ``indicators`` (training std of the model's frozen target scaler)."""
    mean = model.predict(test.X).mean
    cols = [INDICATORS.index(n) for n in indicators]
    vals = [standardised_mae(test.Y[:, p], mean[:, p], float(model.y_scaler.std[p]), test.C[:, p]) for p in cols]
    return float(np.nanmean(vals))


def _pct(before: float, after: float) -> float:
    return 100.0 * (after - before) / max(abs(before), 1e-12)


def run_one(
    model: TraversabilityModel,
    anchor: SampleSet,
    stream: SampleSet,
    tests: Mapping[str, SampleSet],
    method: str,
    seed: int,
    config: StreamStudyConfig,
    workdir: Path,
    event_log: Path | None = None,
    offline: SampleSet | None = None,
    selection: SampleSet | None = None,
) -> dict[str, Any]:
    """One (method, seed) pass over the stream; metrics, counts and the anchor trajectory.

    ``offline``: samples replayed beside the online memory (Eq. paper_replay_set), as the
    trials' learner replays its train run's fit split; Table II's study passes none unless
    ``replay_initial`` (the paper's stream study replays online contacts only).
    ``selection``: the offline model-selection split refit candidates stop on."""
    phases = stream_phases(stream)
    floor = [s for s in tests if s not in {p.surface for p in phases}]
    cfg = ContinualConfig.from_dict(
        {**config.continual.to_dict(), "variant": method, "mode": "inline", "seed": int(seed)}
    )
    learner = ContinualLearner(
        model,
        anchor,
        cfg,
        checkpoint_path=workdir / f"{method}_{seed}.pt",
        event_log=event_log,
        offline=offline.arrays if offline is not None else None,
        selection=selection.arrays if selection is not None else None,
    )
    from scripts.experiments.stream_stats import anchor_terms, contact_errors

    ind = config.eval_indicators
    smae = [{s: surface_smae(learner.deployed, t, ind) for s, t in tests.items()}]
    errs = [{s: contact_errors(learner.deployed, t, ind) for s, t in tests.items()}]
    for ph in phases:
        learner.observe_set(stream[np.arange(ph.start, ph.end)])
        smae.append({s: surface_smae(learner.deployed, t, ind) for s, t in tests.items()})
        errs.append({s: contact_errors(learner.deployed, t, ind) for s, t in tests.items()})
    j0 = float(model.nll(*anchor.arrays))
    j_final = float(learner.deployed.nll(*anchor.arrays))
    contacts = {
        "adapt": {ph.surface: (errs[i][ph.surface], errs[i + 1][ph.surface]) for i, ph in enumerate(phases)},
        "lab": {f: (errs[0][f], errs[-1][f]) for f in floor},
        "anchor": (anchor_terms(model, *anchor.arrays), anchor_terms(learner.deployed, *anchor.arrays)),
    }
    adapt = {ph.surface: -_pct(smae[i][ph.surface], smae[i + 1][ph.surface]) for i, ph in enumerate(phases)}
    st = learner.stats()
    return {
        "method": method,
        "seed": int(seed),
        "adapt_pct": float(np.mean(list(adapt.values()))),
        "adapt_per_surface_pct": adapt,
        "lab_pct": float(np.mean([_pct(smae[0][f], smae[-1][f]) for f in floor])) if floor else float("nan"),
        "anchor_nll_pct": _pct(j0, j_final),
        "anchor_nll_initial": j0,
        "anchor_nll_final": j_final,
        "final_macro_mae": float(np.mean(list(smae[-1].values()))),
        "smae_by_phase": smae,
        "opportunities": st["updates"],
        "promoted": st["promoted"],
        "gate_rejected": st["anchor_degraded"],
        "recent_rejected": st["recent_not_improved"],
        "non_finite": st["non_finite_candidate"],
        "duplicates": st["duplicates"],
        "max_memory": st["memory"],
        "max_replay_drawn": st["max_replay_drawn"],
        "by_candidate": candidate_counts(learner.events),
        "events": [
            {k: e[k] for k in ("n_observed", "J_anc_cur", "J_anc_cand", "J_anc_deployed", "reason", "candidate")}
            for e in learner.events
        ],
        "contacts": contacts,  # per-contact errors for the bootstrap (not written to runs.json)
    }


def candidate_counts(events: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """Update opportunities and promotions per candidate kind (``steps`` / ``refit``)."""
    out: dict[str, dict[str, int]] = {}
    for e in events:
        row = out.setdefault(str(e["candidate"]), {"opportunities": 0, "promoted": 0})
        row["opportunities"] += 1
        row["promoted"] += int(e["decision"] == "promoted")
    return out


def summarise(runs: Sequence[Mapping[str, Any]], methods: Sequence[str]) -> dict[str, dict[str, float]]:
    """Seed means of the Table II figures; candidate counts are totals over the seeds (as the paper's)."""
    out: dict[str, dict[str, float]] = {}
    for m in methods:
        rs = [r for r in runs if r["method"] == m]
        row: dict[str, float] = {k: float(np.mean([r[k] for r in rs])) for k in SUMMARY_FIELDS[:4]}
        row.update({f"{k}_min": float(np.min([r[k] for r in rs])) for k in SUMMARY_FIELDS[:4]})
        row.update({f"{k}_max": float(np.max([r[k] for r in rs])) for k in SUMMARY_FIELDS[:4]})
        for k in ("promoted", "gate_rejected", "recent_rejected", "non_finite", "opportunities"):
            row[k] = int(sum(r[k] for r in rs))
        kinds = sorted({kind for r in rs for kind in r.get("by_candidate", {})})
        if kinds != ["steps"] and kinds:  # split by candidate kind only when refits ran
            row["by_candidate"] = {
                kind: {
                    c: int(sum(r["by_candidate"].get(kind, {}).get(c, 0) for r in rs))
                    for c in ("opportunities", "promoted")
                }
                for kind in kinds
            }
        out[m] = row
    return out


def run_stream_study(
    initial_floor_set: SampleSet,
    anchor_set: SampleSet,
    stream_set: SampleSet,
    test_sets: Mapping[str, SampleSet],
    config: StreamStudyConfig | None = None,
    initial_model: TraversabilityModel | None = None,
    event_dir: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Table II and Fig. 2 data for one stream order: ``{"summary", "runs", "phases", ...}``.

    ``test_sets`` must hold every stream surface plus at least one other (the floor).
    ``initial_model`` skips the floor fit (it must not have seen the anchor).
    """
    config = config or StreamStudyConfig()
    phases = stream_phases(stream_set)
    missing = [p.surface for p in phases if p.surface not in test_sets]
    if missing:
        raise ValueError(f"no independent test set for stream surface(s) {missing}; have {sorted(test_sets)}")
    if len(test_sets) <= len(phases):
        raise ValueError("test_sets needs the initial (floor) surface besides the stream surfaces")
    if len(anchor_set) == 0 or len(initial_floor_set) == 0:
        raise ValueError("the initial and anchor sets must not be empty")
    model = initial_model or train_initial_model(initial_floor_set, config)
    offline = selection = None
    if config.replay_initial:  # the same grouped split the initial model was fitted and selected on
        fit_idx, sel_idx = initial_split(initial_floor_set, config)
        offline, selection = initial_floor_set[fit_idx], initial_floor_set[sel_idx]
    runs = []
    with tempfile.TemporaryDirectory(prefix="go2trav_stream_") as tmp:
        for method in config.methods:
            for seed in config.seeds:
                if progress is not None:
                    progress(f"{method} seed {seed}")
                log = None if event_dir is None else Path(event_dir) / f"events_{method}_{seed}.jsonl"
                if log is not None and log.exists():
                    log.unlink()
                runs.append(
                    run_one(
                        model,
                        anchor_set,
                        stream_set,
                        test_sets,
                        method,
                        seed,
                        config,
                        Path(tmp),
                        event_log=log,
                        offline=offline,
                        selection=selection,
                    )
                )
    from scripts.experiments.stream_stats import bootstrap_table

    return {
        "summary": summarise(runs, config.methods),
        "runs": runs,
        "ci": bootstrap_table(runs, config.methods, n_boot=config.n_boot),
        "order": [p.surface for p in phases],
        "phases": [asdict(p) for p in phases],
        "n_stream": len(stream_set),
        "seeds": list(config.seeds),
        "initial_model": model,
    }


def run_sensitivity(
    model: TraversabilityModel,
    initial: SampleSet,
    anchor: SampleSet,
    stream: SampleSet,
    tests: Mapping[str, SampleSet],
    config: StreamStudyConfig,
    progress: Callable[[str], None] | None = None,
) -> list[dict[str, Any]]:
    """The sensitivity table: ``clp`` and ``replay`` at each of ``config.sensitivity_lrs`` on ``stream``.

    Reported beside the calibrated headline and never used to choose it.
    """
    from dataclasses import replace

    methods = tuple(m for m in ("clp", "replay") if m in config.methods) or ("clp", "replay")
    rows = []
    for lr in config.sensitivity_lrs:
        cfg = replace(config, methods=methods, continual=replace(config.continual, lr=float(lr)))
        res = run_stream_study(
            initial,
            anchor,
            stream,
            tests,
            cfg,
            initial_model=model,
            progress=None if progress is None else (lambda m, lr=lr: progress(f"lr {lr:g}: {m}")),
        )
        for m in methods:
            s = res["summary"][m]
            rows.append(
                {
                    "lr": float(lr),
                    "method": m,
                    **{
                        k: s[k]
                        for k in (
                            "promoted",
                            "gate_rejected",
                            "opportunities",
                            "adapt_pct",
                            "lab_pct",
                            "anchor_nll_pct",
                        )
                    },
                }
            )
    return rows
