"""Fitting the evidential regressor (paper, Sec. III-C, Eq. paper_evidential_loss).

Two entry points share one optimisation step:

* :func:`train_steps` runs a fixed number of optimiser steps (AdamW, or SGD with
  momentum: :data:`OPTIMIZERS`) from the model's current parameters on given arrays and
  confidences; the continual learner's candidate update (<= 50 steps from the deployed
  parameters, Sec. III-D) is exactly this.
* :func:`fit` trains offline epoch by epoch with early stopping on the validation
  confidence-weighted NIG NLL, restores the best parameters, and fixes the score
  normaliser's reference percentiles on the training split.

Scalers are never refitted here: they belong to the model and are frozen.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import numpy as np
import torch

from common.config import ConfigMixin
from traversability.learning.optimizers import OPTIMIZERS, make_optimizer  # noqa: F401  (re-exported)
from traversability.learning.regressor import TraversabilityModel, evidential_loss


@dataclass(frozen=True)
class TrainConfig(ConfigMixin):
    """Optimisation settings; defaults are ours where the paper is silent (lambda_e: DESIGN.md)."""

    lr: float = 1e-3
    weight_decay: float = 1e-2
    batch_size: int = 256
    max_epochs: int = 300
    patience: int = 25
    min_delta: float = 1e-4
    lambda_e: float = 0.01
    grad_clip_norm: float = 10.0

    def __post_init__(self) -> None:
        for name in ("lr", "batch_size", "max_epochs", "patience", "grad_clip_norm"):
            if not getattr(self, name) > 0:
                raise ValueError(f"TrainConfig.{name} must be positive, got {getattr(self, name)}")
        for name in ("weight_decay", "min_delta", "lambda_e"):
            if not getattr(self, name) >= 0:  # NaN included
                raise ValueError(f"TrainConfig.{name} must be >= 0, got {getattr(self, name)}")


class FitError(ValueError):
    """:func:`fit` validated no epoch: the validation NLL was not finite after any of them (a
    diverged fit). No weights are kept that validation could not select."""


@dataclass
class FitResult:
    """What :func:`fit` did: best epoch and validation NLL, per-epoch history, wall time."""

    best_epoch: int
    best_val_nll: float
    epochs_run: int
    stopped_early: bool
    wall_s: float
    history: list[dict[str, float]] = field(default_factory=list)


def _tensors(model: TraversabilityModel, X: np.ndarray, Y: np.ndarray, C: np.ndarray):
    X, Y, C = np.asarray(X), np.asarray(Y, dtype=np.float64), np.asarray(C, dtype=np.float64)
    if not (len(X) == len(Y) == len(C)):
        raise ValueError(f"X, Y, C have {len(X)}, {len(Y)}, {len(C)} rows")
    if C.shape != Y.shape or np.any(C < 0):
        raise ValueError(f"C must match Y's shape {Y.shape} and be >= 0")
    xs = model.standardise(X)
    ys = torch.from_numpy(np.where(C > 0, model.y_scaler.transform(Y), 0.0).astype(np.float32))
    return xs, ys, torch.from_numpy(C.astype(np.float32))


def _steps(
    model: TraversabilityModel,
    opt: torch.optim.Optimizer,
    data,
    steps: int,
    batch_size: int,
    gen: torch.Generator,
    lambda_e: float,
    clip: float,
) -> list[float]:
    xs, ys, cs = data
    n = len(xs)
    losses: list[float] = []
    perm, pos = torch.randperm(n, generator=gen), 0
    model.net.train()
    for _ in range(steps):
        if pos >= n:
            perm, pos = torch.randperm(n, generator=gen), 0
        idx = perm[pos : pos + batch_size]
        pos += batch_size
        loss = evidential_loss(model.net(xs[idx]), ys[idx], cs[idx], lambda_e=lambda_e)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.net.parameters(), clip)
        opt.step()
        losses.append(float(loss.detach()))
    model.net.eval()
    return losses


def train_steps(
    model: TraversabilityModel,
    X: np.ndarray,
    Y: np.ndarray,
    C: np.ndarray,
    steps: int,
    lr: float = 1e-3,
    batch_size: int = 64,
    seed: int = 0,
    lambda_e: float = 0.01,
    weight_decay: float = 0.0,
    grad_clip_norm: float = 10.0,
    optimizer: str = "adamw",
    momentum: float = 0.9,
) -> list[float]:
    """Run ``steps`` steps of a fresh ``optimizer`` (:func:`make_optimizer`) on (X, Y, C) from
    the model's current parameters, in place.

    The loss is Eq. (paper_evidential_loss) with the model's frozen scalers; minibatches
    are seeded reshuffles of the given rows. Returns the per-step losses. Copy the model
    first (:meth:`TraversabilityModel.copy`) to keep the deployed one untouched.
    """
    if steps < 0 or batch_size <= 0 or not lr > 0:
        raise ValueError(f"train_steps needs steps >= 0, batch_size > 0, lr > 0; got {steps}, {batch_size}, {lr}")
    if len(X) == 0:
        raise ValueError("train_steps needs at least one sample")
    data = _tensors(model, X, Y, C)
    opt = make_optimizer(model.net.parameters(), optimizer, lr, weight_decay, momentum)
    gen = torch.Generator().manual_seed(int(seed))
    return _steps(model, opt, data, int(steps), int(batch_size), gen, lambda_e, grad_clip_norm)


def _val_nll(model: TraversabilityModel, data) -> float:
    xs, ys, cs = data
    with torch.no_grad():
        return float(evidential_loss(model.net(xs), ys, cs, lambda_e=0.0))


def _arrays(obj) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if hasattr(obj, "X") and hasattr(obj, "Y") and hasattr(obj, "C"):
        return obj.X, obj.Y, obj.C
    X, Y, C = obj
    return X, Y, C


def fit(
    model: TraversabilityModel,
    train_set,
    val_set,
    config: TrainConfig | None = None,
    seed: int = 0,
    progress: bool = True,
) -> FitResult:
    """Train with early stopping on validation NLL; restore the best epoch; set score reference.

    ``train_set`` / ``val_set``: a :class:`~traversability.learning.dataset.SampleSet` or a tuple
    (X, Y, C). The model's scalers must already be fitted on the training split
    (:meth:`TraversabilityModel.from_training_data`). Raises :class:`FitError` when no epoch's
    validation NLL is finite (the model then holds the last epoch's weights: discard it).
    """
    config = config or TrainConfig()
    Xt, Yt, Ct = _arrays(train_set)
    Xv, Yv, Cv = _arrays(val_set)
    if len(Xt) == 0 or len(Xv) == 0:
        raise ValueError(f"fit needs non-empty training and validation sets, got {len(Xt)} and {len(Xv)}")
    train, val = _tensors(model, Xt, Yt, Ct), _tensors(model, Xv, Yv, Cv)
    opt = torch.optim.AdamW(model.net.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    gen = torch.Generator().manual_seed(int(seed))
    steps_per_epoch = max(1, math.ceil(len(Xt) / config.batch_size))
    best = (math.inf, -1, copy.deepcopy(model.net.state_dict()))
    history: list[dict[str, float]] = []
    t0 = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.max_epochs, desc="train", unit="epoch", leave=False, disable=None)  # terminal only
    stopped = False
    epoch = 0
    try:
        for epoch in range(1, config.max_epochs + 1):
            losses = _steps(
                model, opt, train, steps_per_epoch, config.batch_size, gen, config.lambda_e, config.grad_clip_norm
            )
            val_nll = _val_nll(model, val)
            history.append({"epoch": epoch, "train_loss": float(np.mean(losses)), "val_nll": val_nll})
            if math.isfinite(val_nll) and val_nll < best[0] - config.min_delta:
                best = (val_nll, epoch, copy.deepcopy(model.net.state_dict()))
            if bar is not None:
                bar.update(1)
                bar.set_postfix(val_nll=f"{val_nll:.4f}", best=f"{best[0]:.4f}@{best[1]}")
            if epoch - best[1] >= config.patience and best[1] > 0:
                stopped = True
                break
    finally:
        if bar is not None:
            bar.close()
    if best[1] < 0:
        raise FitError(f"validation selected no epoch: the validation NLL was finite after none of the {epoch} epochs")
    model.net.load_state_dict(best[2])
    model.net.eval()
    model.set_score_reference(Xt)
    return FitResult(
        best_epoch=best[1],
        best_val_nll=best[0],
        epochs_run=epoch,
        stopped_early=stopped,
        wall_s=time.perf_counter() - t0,
        history=history,
    )
