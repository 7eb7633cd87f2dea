"""Learning rate of CL-P's candidate optimiser, calibrated before any stream is seen.

The paper gives no learning rate for its <= 50 candidate steps. A candidate that moves
the model more than rho_max on data it already fits cannot pass Eq. (paper_promotion_gate)
whatever it learns, so the rate is fixed by *null candidates* on the initial (floor)
data alone:

1. The model's own fit split plays the consolidated online memory and supplies each null
   candidate's recent-train block (``min_recent_train`` rows drawn at random): data the
   model was already fitted on, so an ideal optimiser would leave it unchanged.
2. Each null candidate is trained by :meth:`ContinualLearner.train_candidate`, i.e.
   exactly the real protocol: <= ``max_steps`` steps, the same batch size, the replay
   rule of Eq. (paper_replay_set) (<= ``replay_max`` rows from the memory), a fresh
   optimiser per candidate (the documented choice, DESIGN.md "candidate").
3. Its change is |J(cand) - J(cur)| / max(|J(cur)|, 1e-6) on the model-selection split
   (held-out floor data), the anchor test's scale.
4. For each lr of ``lr_grid`` the median over ``calibration_k`` optimiser seeds is taken;
   the chosen lr is the largest whose median change is <= rho_max.

Only the fit and model-selection split are passed in: the anchor, the test sets and the
stream never reach this module.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from traversability.continual.gate import ANCHOR_SCALE_FLOOR
from traversability.continual.learner import ContinualConfig, ContinualLearner, _xyc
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

    @property
    def lr(self) -> float:
        return self.overridden_by if self.overridden_by is not None else self.chosen_lr

    def to_dict(self) -> dict[str, Any]:
        return {
            "grid": list(self.grid),
            "per_lr_median_change": {repr(k): v for k, v in self.per_lr_median_change.items()},
            "chosen_lr": self.chosen_lr,
            "rho_max": self.rho_max,
            "k": self.k,
            "lr_used": self.lr,
            "overridden_by_lr_flag": self.overridden_by,
        }


def null_candidate_changes(
    model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig, lr: float
) -> np.ndarray:
    """Relative |ΔJ| on ``selection_set`` of ``config.calibration_k`` null candidates at ``lr``."""
    fit, sel = _xyc(fit_set), _xyc(selection_set)
    n_rec = min(config.min_recent_train, len(fit[0]))
    j_cur = float(model.nll(*sel))
    out = []
    for i in range(config.calibration_k):
        cfg = replace(config, variant="clp", mode="inline", lr=float(lr), seed=int(config.seed) + i)
        learner = ContinualLearner(model, sel, cfg)  # no checkpoint, no event log
        learner.memory.add(*fit)
        rows = np.sort(np.random.default_rng([cfg.seed, 0x5EED]).choice(len(fit[0]), n_rec, replace=False))
        cand, _ = learner.train_candidate(0, tuple(a[rows] for a in fit))
        out.append(abs(float(cand.nll(*sel)) - j_cur) / max(abs(j_cur), ANCHOR_SCALE_FLOOR))
    return np.asarray(out)


def calibrate_lr(model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig) -> Calibration:
    """Largest lr of ``config.lr_grid`` whose median null-candidate change is <= rho_max.

    ``fit_set``: the initial model's fit split; ``selection_set``: its model-selection split
    (both (X, Y, C) or SampleSets). Raises :class:`CalibrationError` when no lr qualifies.
    """
    grid = tuple(sorted(config.lr_grid, reverse=True))
    med = {lr: float(np.median(null_candidate_changes(model, fit_set, selection_set, config, lr))) for lr in grid}
    ok = [lr for lr in grid if med[lr] <= config.rho_max]
    if not ok:
        best = min(grid, key=lambda lr: med[lr])
        raise CalibrationError(
            f"lr_grid {list(grid)}: no lr keeps the median null-candidate change <= rho_max "
            f"{config.rho_max}; closest lr {best:g} changes J by {med[best]:.5f}"
        )
    return Calibration(grid, med, max(ok), config.rho_max, config.calibration_k)


def calibrated_config(
    model: TraversabilityModel, fit_set, selection_set, config: ContinualConfig, lr: float | None = None
) -> tuple[ContinualConfig, Calibration]:
    """``config`` with its lr calibrated (or ``lr`` when given, recorded as an override)."""
    if lr is not None:
        if not lr > 0:
            raise ValueError(f"--lr must be > 0, got {lr}")
        cal = Calibration(tuple(config.lr_grid), {}, None, config.rho_max, config.calibration_k, float(lr))
    else:
        cal = calibrate_lr(model, fit_set, selection_set, config)
    return replace(config, lr=float(cal.lr)), cal
