"""Optimiser and learning rate of CL-P's candidates, calibrated before any stream is seen.

The paper gives neither the optimiser nor the learning rate of its <= 50 candidate steps.
A candidate that degrades the model by more than rho_max on data it already fits cannot
pass the anchor test of Eq. (paper_promotion_gate) whatever it learns, so the rate is
fixed by *null candidates* on the initial (floor) data alone:

1. The model's own fit split plays the consolidated online memory and supplies each null
   candidate's recent-train block (``min_recent_train`` rows drawn at random): data the
   model was already fitted on, so an ideal optimiser would leave it unchanged.
2. Each null candidate is trained by :meth:`ContinualLearner.train_candidate`, i.e.
   exactly the real protocol: <= ``max_steps`` steps of ``config.optimizer``, the same
   batch size, the replay rule of Eq. (paper_replay_set) (<= ``replay_max`` rows from the
   memory; with ``replay_scope: consolidate`` every memory row, and the fit split again as the
   offline set, as in a trial), a fresh optimiser per candidate (the documented choice,
   DESIGN.md "candidate").
3. Its change is (J(cand) - J(cur)) / max(|J(cur)|, 1e-6) on the model-selection split
   (held-out floor data), the anchor test's scale. The change is *signed*, as the anchor
   test is one-sided: a candidate that lowers J on held-out floor data passes it. (The
   two-sided |change| used before counted such improvements as harm: on the quick stream's
   floor data 4 of 5 null AdamW candidates at lr 1e-5 *lower* J_sel by ~0.25 %, which
   made 1e-4 ... 1e-5 look like a plateau of 0.2-0.3 % and pushed the lr to 3e-6, where a
   candidate learns almost nothing.)
4. For each lr of ``lr_grid`` the median over ``calibration_k`` optimiser seeds is taken;
   the chosen lr is the largest lr that meets rho_max *together with every smaller lr of
   the grid* (the top of the stable range, scanning up from the smallest lr). A lone lr
   above the first failing one is not taken: far too large a step scrambles the model and
   its median change can land below rho_max by chance (AdamW at 0.1 on the quick floor
   data: median -0.3 %, |change| 2.1 %, while 0.03 ... 3e-4 all fail).

The optimiser itself (``ContinualConfig.optimizer``) is chosen by a rule that, too, sees
floor data only (:func:`optimizer_table`, :func:`choose_optimizer`). Optimisers step on
different lr scales, so they are compared at equal cost to the floor, the quantity the
anchor test bounds:

* a *synthetic new surface* is made from the fit split's recent-train block: every
  descriptor moved by ``informative_shift_std`` floor standard deviations per dimension
  (fixed random signs, seeded), every target by as many floor standard deviations; the
  memory holds the other fit rows, unshifted;
* for every lr of the optimiser's stable range, ``calibration_k`` candidates are trained on
  it; their *gain* is the relative change of J on the equally shifted selection split (the
  new surface's recent validation), their *floor change* that on the unshifted selection
  split (the anchor test's stand-in);
* each optimiser's *floor-matched* lr is the largest lr that, with every smaller lr of its
  stable range, keeps the median floor change <= rho_max; the optimiser whose median gain
  is the most negative at its floor-matched lr is the one to use.

The lr itself is still the null-candidate rule above (steps 1-4). The stream report
recomputes this table on each run's own floor data beside the headline. (A first version of
the rule shifted targets only: with the floor's own descriptors a candidate cannot learn
the new surface without moving the floor, so it could not see how much each optimiser
leaks into the floor; it preferred sgd, whose candidates on the quick stream then failed
the anchor test 35 times in 38, see README.)

Only the fit and model-selection split are passed in: the anchor, the test sets and the
stream never reach this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from traversability.continual.config import ContinualConfig
from traversability.continual.gate import relative_change
from traversability.continual.learner import ContinualLearner, _xyc
from traversability.learning.optimizers import OPTIMIZERS
from traversability.learning.regressor import TraversabilityModel


class CalibrationError(ValueError):
    """No lr of the grid meets rho_max; the message names the closest one."""


@dataclass(frozen=True)
class Calibration:
    """Outcome of :func:`calibrate_lr` (written to summary.json as ``calibration``)."""

    grid: tuple[float, ...]
    per_lr_median_change: dict[float, float]
    chosen_lr: float | None
    rho_max: float
    k: int
    overridden_by: float | None = None  # --lr given: used instead of the calibrated lr
    optimizer: str = "adamw"
    per_lr_median_abs_change: dict[float, float] | None = None  # reported only, not used
    optimizer_table: tuple[dict[str, Any], ...] = ()  # :func:`optimizer_table`, when computed

    @property
    def lr(self) -> float:
        return self.overridden_by if self.overridden_by is not None else self.chosen_lr

    def to_dict(self) -> dict[str, Any]:
        return {
            "optimizer": self.optimizer,
            "grid": list(self.grid),
            "per_lr_median_change": {repr(k): v for k, v in self.per_lr_median_change.items()},
            "per_lr_median_abs_change": {repr(k): v for k, v in (self.per_lr_median_abs_change or {}).items()},
            "chosen_lr": self.chosen_lr,
            "rho_max": self.rho_max,
            "k": self.k,
            "lr_used": self.lr,
            "overridden_by_lr_flag": self.overridden_by,
            "optimizer_table": [dict(r) for r in self.optimizer_table],
        }


def _step_config(config: ContinualConfig, lr: float, i: int) -> ContinualConfig:
    """Config of calibration candidate ``i`` at ``lr``: inline, seeded, always a step candidate
    (the rule calibrates the <= max_steps protocol; refit candidates take no lr)."""
    return replace(config, variant="clp", mode="inline", lr=float(lr), seed=int(config.seed) + i, refit_every=0)


def _candidates(model, memory, blocks, selection, config: ContinualConfig, lr: float) -> np.ndarray:
    """Signed relative change of J on ``selection`` of one candidate per (memory, block) pair."""
    j_cur = float(model.nll(*selection))
    out = []
    for i, (mem, block) in enumerate(zip(memory, blocks)):
        cfg = _step_config(config, lr, i)
        # no checkpoint, no event log; a consolidating candidate also replays every row of the
        # memory as the offline set, as a trial's learner replays the fit split it is given
        offline = mem if cfg.replay_scope == "consolidate" else None
        learner = ContinualLearner(model, selection, cfg, offline=offline)
        learner.memory.add(*mem)
        cand, _ = learner.train_candidate(0, block)
        out.append(relative_change(cand.nll(*selection), j_cur))
    return np.asarray(out)


def _recent_rows(n: int, config: ContinualConfig, i: int) -> np.ndarray:
    n_rec = min(config.min_recent_train, n)
    return np.sort(np.random.default_rng([int(config.seed) + i, 0x5EED]).choice(n, n_rec, replace=False))


def null_candidate_changes(
    model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig, lr: float
) -> np.ndarray:
    """Signed relative ΔJ on ``selection_set`` of ``config.calibration_k`` null candidates at ``lr``."""
    fit, sel = _xyc(fit_set), _xyc(selection_set)
    k = config.calibration_k
    blocks = [tuple(a[_recent_rows(len(fit[0]), config, i)] for a in fit) for i in range(k)]
    return _candidates(model, [fit] * k, blocks, sel, config, lr)


def _surface_shift(model: TraversabilityModel, shift_std: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(descriptor offset, target offset) of the synthetic new surface: ``shift_std`` floor stds."""
    signs = np.random.default_rng([int(seed), 0x5A1F]).choice([-1.0, 1.0], size=model.config.input_dim)
    dx = (float(shift_std) * np.asarray(model.x_scaler.std, np.float64) * signs).astype(np.float32)
    return dx, float(shift_std) * np.asarray(model.y_scaler.std, np.float64)


def informative_candidate_changes(
    model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig, lr: float, shift_std: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """(gain, floor change) of ``calibration_k`` candidates on a synthetic new surface.

    The recent-train block is drawn as in :func:`null_candidate_changes` and moved by
    :func:`_surface_shift` (descriptors and targets); the memory holds the remaining fit
    rows, unshifted. Gain: signed relative ΔJ on the equally shifted selection split
    (negative: learnt); floor change: signed relative ΔJ on the unshifted selection split.
    """
    fit, sel = _xyc(fit_set), _xyc(selection_set)
    dx, dy = _surface_shift(model, shift_std, config.seed)
    new_sel = (sel[0] + dx, sel[1] + dy, sel[2])
    j_new, j_floor = float(model.nll(*new_sel)), float(model.nll(*sel))
    gain, floor = [], []
    for i in range(config.calibration_k):
        rows = _recent_rows(len(fit[0]), config, i)
        rest = np.setdiff1d(np.arange(len(fit[0])), rows)
        cfg = _step_config(config, lr, i)
        learner = ContinualLearner(model, sel, cfg)  # no checkpoint, no event log
        learner.memory.add(*(a[rest] for a in fit))
        cand, _ = learner.train_candidate(0, (fit[0][rows] + dx, fit[1][rows] + dy, fit[2][rows]))
        gain.append(relative_change(cand.nll(*new_sel), j_new))
        floor.append(relative_change(cand.nll(*sel), j_floor))
    return np.asarray(gain), np.asarray(floor)


def _medians(model, fit_set, selection_set, config: ContinualConfig, grid):
    signed, absolute = {}, {}
    for lr in grid:
        ch = null_candidate_changes(model, fit_set, selection_set, config, lr)
        signed[lr], absolute[lr] = float(np.median(ch)), float(np.median(np.abs(ch)))
    return signed, absolute


def _stable(grid, med: dict[float, float], rho_max: float) -> list[float]:
    """The lrs from the smallest of ``grid`` up to (not including) the first whose median exceeds
    rho_max, or is not a number (a null candidate that diverged: NaN meets no bound)."""
    out = []
    for lr in sorted(grid):
        if not med[lr] <= rho_max:
            break
        out.append(lr)
    return out


def calibrate_lr(model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig) -> Calibration:
    """Top of the stable range of ``config.lr_grid``: the largest lr that, with every smaller
    one, keeps the median signed null-candidate change <= rho_max (module docstring, step 4).

    ``fit_set``: the initial model's fit split; ``selection_set``: its model-selection split
    (both (X, Y, C) or SampleSets). Raises :class:`CalibrationError` when no lr qualifies.
    """
    grid = tuple(sorted(config.lr_grid, reverse=True))
    med, med_abs = _medians(model, fit_set, selection_set, config, grid)
    ok = _stable(grid, med, config.rho_max)
    if not ok:
        best = min(grid, key=lambda lr: (math.isnan(med[lr]), med[lr]))  # a NaN is never the closest
        raise CalibrationError(
            f"lr_grid {list(grid)}: no lr keeps the median null-candidate change <= rho_max "
            f"{config.rho_max} ({config.optimizer}); closest lr {best:g} changes J by {med[best]:.5f}"
        )
    return Calibration(
        grid,
        med,
        max(ok),
        config.rho_max,
        config.calibration_k,
        optimizer=config.optimizer,
        per_lr_median_abs_change=med_abs,
    )


def optimizer_table(
    model: TraversabilityModel,
    fit_set,
    selection_set,
    config: ContinualConfig,
    optimizers: tuple[str, ...] = OPTIMIZERS,
    calibration: Calibration | None = None,
) -> list[dict[str, Any]]:
    """Optimiser x lr: median null change (signed and |.|) and, on the stable range
    (:func:`calibrate_lr`), the median gain and floor change on the synthetic new surface
    (:func:`informative_candidate_changes`). ``calibrated`` marks each optimiser's
    null-candidate lr, ``floor_matched`` the lr at which :func:`choose_optimizer` compares.
    ``calibration`` (of ``config``, same grid) supplies its optimiser's null medians instead of
    training them again."""
    grid = tuple(sorted(config.lr_grid, reverse=True))
    rows = []
    for name in optimizers:
        cfg = replace(config, optimizer=name)
        known = calibration is not None and calibration.optimizer == name and calibration.per_lr_median_abs_change
        if known and set(calibration.per_lr_median_change) == set(grid):
            med, med_abs = calibration.per_lr_median_change, calibration.per_lr_median_abs_change
        else:
            med, med_abs = _medians(model, fit_set, selection_set, cfg, grid)
        ok = _stable(grid, med, cfg.rho_max)
        info = {}
        for lr in ok:
            gain, floor = informative_candidate_changes(
                model, fit_set, selection_set, cfg, lr, cfg.informative_shift_std
            )
            info[lr] = (float(np.median(gain)), float(np.median(floor)))
        matched = _stable(ok, {lr: v[1] for lr, v in info.items()}, cfg.rho_max)
        for lr in grid:
            rows.append(
                {
                    "optimizer": name,
                    "lr": float(lr),
                    "null_median_change": med[lr],
                    "null_median_abs_change": med_abs[lr],
                    "meets_rho_max": lr in ok,
                    "informative_median_gain": info[lr][0] if lr in info else None,
                    "informative_median_floor_change": info[lr][1] if lr in info else None,
                    "calibrated": bool(ok) and lr == max(ok),
                    "floor_matched": bool(matched) and lr == max(matched),
                }
            )
    return rows


def choose_optimizer(table: list[dict[str, Any]]) -> str | None:
    """The optimiser whose candidates gain most on the synthetic new surface at its floor-matched lr."""
    best = [r for r in table if r["floor_matched"] and math.isfinite(r["informative_median_gain"])]
    return min(best, key=lambda r: r["informative_median_gain"])["optimizer"] if best else None


def calibrated_config(
    model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig, lr: float | None = None
) -> tuple[ContinualConfig, Calibration]:
    """``config`` with its lr calibrated (or ``lr`` when given, recorded as an override)."""
    if lr is not None:
        if not lr > 0:
            raise ValueError(f"--lr must be > 0, got {lr}")
        cal = Calibration(
            tuple(config.lr_grid), {}, None, config.rho_max, config.calibration_k, float(lr), optimizer=config.optimizer
        )
    else:
        cal = calibrate_lr(model, fit_set, selection_set, config)
    return replace(config, lr=float(cal.lr)), cal
