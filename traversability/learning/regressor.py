"""Compact multi-head evidential regressor (paper, Sec. III-C).

Standardised 384-d descriptors pass a shared 384 -> 128 -> 64 trunk and five independent
64 -> 32 -> 4 heads; each head gives the Normal-Inverse-Gamma (NIG) parameters
(gamma, nu, alpha, beta) of one indicator, with nu > 0, alpha > 1, beta > 0 enforced by
softplus. Uncertainties follow Eq. (paper_evidential_uncertainty); training minimises the
confidence-weighted objective of Eq. (paper_evidential_loss), whose NIG negative
log-likelihood is that of deep evidential regression (Amini et al., "Deep Evidential
Regression", NeurIPS 2020, Eq. 8): :mod:`traversability.learning.evidential_loss`.

:class:`TraversabilityModel` wraps the network with the frozen input and target scalers,
the score normaliser and the configuration, and is what one checkpoint file holds. The losses
and the scaler (:class:`~traversability.learning.standardizer.Standardizer`) import from here
as before.
"""

from __future__ import annotations

import copy as _copy
import os
import pickle
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from common.atomic import write_atomic
from common.config import ConfigMixin
from traversability.contacts.indicators import INDICATORS, N_INDICATORS
from traversability.learning.evidential_loss import evidence_regulariser, evidential_loss, nig_nll  # noqa: F401  (re-exported)
from traversability.learning.scoring import ScoreNormalizer
from traversability.learning.standardizer import Standardizer

CHECKPOINT_FORMAT = "go2trav-evidential-regressor"
CHECKPOINT_VERSION = 1
_MIN_POSITIVE = 1e-6  # floor added after softplus so nu, alpha - 1 and beta stay > 0 in float32


@dataclass(frozen=True)
class RegressorConfig(ConfigMixin):
    """Architecture of the evidential MLP (defaults: DESIGN.md, "regressor").

    ``input_dim`` is the network's input width. ``distance_input`` (ours, issue 21; default
    off, the paper's input is the descriptor alone): the last input column is the patch's view
    distance in metres (planar camera-to-footprint-centre distance, ``view_distance_m``),
    standardised by the frozen input scaler like every other column, so the regressor can
    condition on how far away a patch was seen; ``input_dim`` then counts it (385 for the
    384-d texture descriptor). :func:`model_inputs` builds that input in one place for training,
    the map and the continual learner.
    """

    input_dim: int = 384
    trunk_dims: tuple[int, ...] = (128, 64)
    head_hidden: int = 32
    n_outputs: int = N_INDICATORS
    distance_input: bool = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "trunk_dims", tuple(int(d) for d in self.trunk_dims))
        for name in ("input_dim", "head_hidden", "n_outputs"):
            if int(getattr(self, name)) <= 0:
                raise ValueError(f"RegressorConfig.{name} must be positive, got {getattr(self, name)}")
        if not self.trunk_dims or min(self.trunk_dims) <= 0:
            raise ValueError(f"RegressorConfig.trunk_dims must be non-empty and positive, got {self.trunk_dims}")
        if not isinstance(self.distance_input, bool):
            raise ValueError(f"RegressorConfig.distance_input must be true or false, got {self.distance_input!r}")
        if self.distance_input and self.input_dim < 2:
            raise ValueError(f"RegressorConfig.input_dim must be >= 2 with distance_input, got {self.input_dim}")

    @property
    def descriptor_dim(self) -> int:
        """Width of the visual descriptor: ``input_dim`` less the distance column, if any."""
        return self.input_dim - int(self.distance_input)


def model_inputs(config: RegressorConfig, descriptors: np.ndarray, distance_m: np.ndarray | None = None) -> np.ndarray:
    """The network input for ``descriptors`` (N, ``config.descriptor_dim``): the descriptors
    themselves, or with ``config.distance_input`` the descriptors and the view distance (N,) in
    metres as one more column. A wrong descriptor width, or a missing (None / NaN) distance that
    the model needs, is a one-line ``ValueError``."""
    D = np.asarray(descriptors)
    want = config.descriptor_dim
    extra = " plus the view distance (regressor.distance_input)" if config.distance_input else ""
    if D.ndim != 2 or D.shape[1] != want:
        raise ValueError(f"descriptors have shape {D.shape}; the model takes {want}-d descriptors{extra}")
    if not config.distance_input:
        return D
    d = np.full(len(D), np.nan) if distance_m is None else np.asarray(distance_m, dtype=np.float64).reshape(-1)
    if d.shape != (len(D),):
        raise ValueError(f"view distances have {d.size} values for {len(D)} descriptors")
    missing = int((~np.isfinite(d)).sum())
    if missing:
        raise ValueError(
            f"the model takes the view distance as an input (regressor.distance_input) but {missing} of "
            f"{len(D)} rows have none (view_distance_m NaN: shards written before it was recorded?)"
        )
    return np.concatenate([D.astype(np.float32, copy=False), d.astype(np.float32)[:, None]], axis=1)


class EvidentialRegressor(nn.Module):
    """Shared trunk plus ``n_outputs`` independent heads, each 64 -> 32 -> 4.

    The heads' weights are stacked along a leading head axis (``head_w1``: (H, 32, 64),
    ``head_w2``: (H, 4, 32)); head h only ever sees its own slice, so the heads are
    independent, and one batched product evaluates all of them.
    """

    def __init__(self, config: RegressorConfig | None = None, seed: int | None = None) -> None:
        super().__init__()
        self.config = config or RegressorConfig()
        cfg = self.config
        gen = torch.Generator().manual_seed(int(seed)) if seed is not None else None
        dims = (cfg.input_dim, *cfg.trunk_dims)
        self.trunk = nn.Sequential(*[m for a, b in zip(dims[:-1], dims[1:]) for m in (nn.Linear(a, b), nn.ReLU())])
        h, k, d = cfg.n_outputs, cfg.head_hidden, dims[-1]
        self.head_w1 = nn.Parameter(torch.empty(h, k, d))
        self.head_b1 = nn.Parameter(torch.empty(h, k))
        self.head_w2 = nn.Parameter(torch.empty(h, 4, k))
        self.head_b2 = nn.Parameter(torch.empty(h, 4))
        self._init(gen)

    def _init(self, gen: torch.Generator | None) -> None:
        """PyTorch's default Linear initialisation, U(+-1/sqrt(fan_in)), from an explicit generator."""
        pairs = [(m.weight, m.bias) for m in self.trunk if isinstance(m, nn.Linear)]
        pairs += [(self.head_w1, self.head_b1), (self.head_w2, self.head_b2)]
        with torch.no_grad():
            for w, b in pairs:
                bound = 1.0 / np.sqrt(w.shape[-1])
                w.uniform_(-bound, bound, generator=gen)
                b.uniform_(-bound, bound, generator=gen)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """``x``: standardised descriptors (B, input_dim) -> (gamma, nu, alpha, beta), each (B, H)."""
        if x.dim() != 2 or x.shape[1] != self.config.input_dim:
            raise ValueError(f"EvidentialRegressor expects (B, {self.config.input_dim}) input, got {tuple(x.shape)}")
        return self._heads(self.trunk(x))

    def forward_unscaled(
        self, x_raw: torch.Tensor, in_mean: torch.Tensor, in_inv_std: torch.Tensor
    ) -> tuple[torch.Tensor, ...]:
        """Same as ``forward((x_raw - in_mean) * in_inv_std)``, with the input scaler folded
        into the first layer (one pass less over the (B, 384) input at inference)."""
        if x_raw.dim() != 2 or x_raw.shape[1] != self.config.input_dim:
            raise ValueError(
                f"EvidentialRegressor expects (B, {self.config.input_dim}) input, got {tuple(x_raw.shape)}"
            )
        first = self.trunk[0]
        w = first.weight * in_inv_std
        z = torch.relu(torch.addmm(first.bias - w @ in_mean, x_raw, w.T))
        return self._heads(self.trunk[2:](z))

    def _heads(self, z: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        h, k = self.head_w1.shape[:2]
        hid = F.relu(z @ self.head_w1.reshape(h * k, -1).T + self.head_b1.reshape(-1))  # (B, H*K)
        hid = hid.view(-1, h, k).transpose(0, 1)  # (H, B, K)
        out = torch.baddbmm(self.head_b2.unsqueeze(1), hid, self.head_w2.transpose(1, 2))  # (H, B, 4)
        gamma = out[..., 0].T
        nu = F.softplus(out[..., 1].T) + _MIN_POSITIVE
        alpha = F.softplus(out[..., 2].T) + 1.0 + _MIN_POSITIVE
        beta = F.softplus(out[..., 3].T) + _MIN_POSITIVE
        return gamma, nu, alpha, beta


@dataclass(frozen=True)
class Prediction:
    """Per-patch predictions in physical units, each (N, 5) (Eq. paper_evidential_uncertainty)."""

    mean: np.ndarray
    var_aleatoric: np.ndarray
    var_epistemic: np.ndarray
    gamma: np.ndarray
    nu: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray

    @property
    def dof(self) -> np.ndarray:
        """Degrees of freedom of the predictive Student-t, 2 alpha."""
        return 2.0 * self.alpha

    @property
    def scale(self) -> np.ndarray:
        """Scale of the predictive Student-t, sqrt(beta (1 + nu) / (nu alpha))."""
        return np.sqrt(self.beta * (1.0 + self.nu) / (self.nu * self.alpha))

    def interval(self, level: float = 0.8) -> tuple[np.ndarray, np.ndarray]:
        """Central ``level`` interval of the predictive Student-t: (lower, upper)."""
        from scipy.stats import t as student_t

        if not 0.0 < level < 1.0:
            raise ValueError(f"interval level must lie in (0, 1), got {level}")
        half = student_t.ppf(0.5 + level / 2.0, self.dof) * self.scale
        return self.mean - half, self.mean + half


def _as_2d(x: np.ndarray, width: int, name: str) -> np.ndarray:
    x = np.asarray(x)
    if x.ndim != 2 or x.shape[1] != width:
        raise ValueError(f"{name} must have shape (N, {width}), got {x.shape}")
    return x


class TraversabilityModel:
    """Network + frozen scalers + score normaliser + configuration: one checkpoint."""

    def __init__(
        self,
        net: EvidentialRegressor,
        x_scaler: Standardizer,
        y_scaler: Standardizer,
        score: ScoreNormalizer | None = None,
    ) -> None:
        cfg = net.config
        if x_scaler.mean.shape != (cfg.input_dim,) or y_scaler.mean.shape != (cfg.n_outputs,):
            raise ValueError(
                f"scalers of widths {x_scaler.mean.shape[0]}/{y_scaler.mean.shape[0]} do not fit "
                f"a network of {cfg.input_dim} inputs and {cfg.n_outputs} outputs"
            )
        self.net, self.x_scaler, self.y_scaler, self.score = net, x_scaler, y_scaler, score

    @classmethod
    def from_training_data(
        cls, X: np.ndarray, Y: np.ndarray, C: np.ndarray, config: RegressorConfig | None = None, seed: int = 0
    ) -> "TraversabilityModel":
        """Fresh network; scalers fitted on the training split (targets where c > 0) and frozen."""
        config = config or RegressorConfig()
        X = _as_2d(X, config.input_dim, "X")
        Y, C = _as_2d(Y, config.n_outputs, "Y"), _as_2d(C, config.n_outputs, "C")
        return cls(EvidentialRegressor(config, seed=seed), Standardizer.fit(X), Standardizer.fit(Y, mask=C > 0))

    @property
    def config(self) -> RegressorConfig:
        return self.net.config

    def inputs(self, descriptors: np.ndarray, distance_m: np.ndarray | None = None) -> np.ndarray:
        """This model's network input for descriptors seen at ``distance_m`` (:func:`model_inputs`)."""
        return model_inputs(self.config, descriptors, distance_m)

    # ---- inference ------------------------------------------------------------------
    def standardise(self, X: np.ndarray) -> torch.Tensor:
        X = _as_2d(X, self.config.input_dim, "X")
        return torch.from_numpy(self.x_scaler.transform(X).astype(np.float32))

    def outputs_finite(self, X: np.ndarray) -> bool:
        """Whether every NIG parameter the model gives for ``X`` is finite (True for no rows)."""
        return len(X) == 0 or all(bool(np.all(np.isfinite(p))) for p in self.predict_standardised(X))

    def predict_standardised(self, X: np.ndarray, batch_size: int = 8192) -> tuple[np.ndarray, ...]:
        """NIG parameters (gamma, nu, alpha, beta) in standardised target units, float64 (N, 5)."""
        X = _as_2d(X, self.config.input_dim, "X")
        mean = torch.from_numpy(self.x_scaler.mean.astype(np.float32))
        inv_std = torch.from_numpy((1.0 / self.x_scaler.std).astype(np.float32))
        outs: list[list[np.ndarray]] = [[], [], [], []]
        was_training = self.net.training
        self.net.eval()
        with torch.no_grad():
            for i in range(0, max(len(X), 1), batch_size):
                xb = torch.from_numpy(np.ascontiguousarray(X[i : i + batch_size], dtype=np.float32))
                for acc, p in zip(outs, self.net.forward_unscaled(xb, mean, inv_std)):
                    acc.append(p.numpy())
        self.net.train(was_training)
        return tuple(np.concatenate(o).astype(np.float64) for o in outs)

    def predict(self, X: np.ndarray, batch_size: int = 8192) -> Prediction:
        """Means, aleatoric and epistemic variances and NIG parameters in physical units."""
        g, nu, a, b = self.predict_standardised(X, batch_size)
        s = self.y_scaler.std
        gamma = self.y_scaler.inverse(g)
        beta = b * s**2  # the NIG's variance parameter scales with std^2
        return Prediction(
            mean=gamma,
            var_aleatoric=beta / (a - 1.0),
            var_epistemic=beta / (nu * (a - 1.0)),
            gamma=gamma,
            nu=nu,
            alpha=a,
            beta=beta,
        )

    def predict_scores(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Property scores in [0, 1] and their epistemic variances (score units), each (N, 5)."""
        if self.score is None:
            raise RuntimeError("this model has no score normaliser yet; call set_score_reference first")
        p = self.predict(X)
        return self.score.score(p.mean), self.score.scale_variance(p.var_epistemic)

    def set_score_reference(self, X_reference: np.ndarray) -> ScoreNormalizer:
        """Fix the 5th/95th score percentiles from predictions on ``X_reference``."""
        self.score = ScoreNormalizer.from_reference(self.predict(X_reference).mean)
        return self.score

    def nll(self, X: np.ndarray, Y: np.ndarray, C: np.ndarray) -> float:
        """Confidence-weighted mean NIG NLL in standardised target units (the gate's J)."""
        Y, C = _as_2d(Y, self.config.n_outputs, "Y"), _as_2d(C, self.config.n_outputs, "C")
        if len(Y) != len(X) or len(C) != len(X):
            raise ValueError(f"nll: X, Y, C have {len(X)}, {len(Y)}, {len(C)} rows")
        g, nu, a, b = (torch.from_numpy(v) for v in self.predict_standardised(X))
        ys = torch.from_numpy(np.where(C > 0, self.y_scaler.transform(Y), 0.0))
        c = torch.from_numpy(np.asarray(C, dtype=np.float64))
        return float(evidential_loss((g, nu, a, b), ys, c, lambda_e=0.0))

    # ---- state and checkpoint -------------------------------------------------------
    def copy(self) -> "TraversabilityModel":
        return TraversabilityModel(_copy.deepcopy(self.net), self.x_scaler, self.y_scaler, self.score)

    def state_dict(self) -> dict[str, Any]:
        """Everything a checkpoint holds, as tensors, lists and plain values."""
        return {
            "format": CHECKPOINT_FORMAT,
            "version": CHECKPOINT_VERSION,
            "indicators": list(INDICATORS),
            "config": self.config.to_dict(),
            "weights": {k: v.detach().clone() for k, v in self.net.state_dict().items()},
            "x_scaler": {"mean": torch.from_numpy(self.x_scaler.mean), "std": torch.from_numpy(self.x_scaler.std)},
            "y_scaler": {"mean": torch.from_numpy(self.y_scaler.mean), "std": torch.from_numpy(self.y_scaler.std)},
            "score": None if self.score is None else self.score.to_dict(),
        }

    @classmethod
    def from_state_dict(
        cls, state: Mapping[str, Any], source: str = "state", expected: RegressorConfig | None = None
    ) -> "TraversabilityModel":
        """Rebuild a model, refusing any mismatch of format, names, configuration or shapes."""
        if state.get("format") != CHECKPOINT_FORMAT:
            raise ValueError(f"{source}: not a regressor checkpoint (format {state.get('format')!r})")
        if tuple(state.get("indicators", ())) != INDICATORS:
            raise ValueError(f"{source}: indicators {state.get('indicators')} differ from {list(INDICATORS)}")
        config = RegressorConfig.from_dict(state["config"])
        if expected is not None:
            for f in fields(RegressorConfig):
                if getattr(config, f.name) != getattr(expected, f.name):
                    raise ValueError(
                        f"{source}: {f.name} is {getattr(config, f.name)} in the checkpoint "
                        f"but {getattr(expected, f.name)} was expected"
                    )
        net = EvidentialRegressor(config)
        own, stored = net.state_dict(), state["weights"]
        if set(own) != set(stored):
            raise ValueError(
                f"{source}: weight names differ; missing {sorted(set(own) - set(stored))}, "
                f"unexpected {sorted(set(stored) - set(own))}"
            )
        for k, v in own.items():
            if tuple(stored[k].shape) != tuple(v.shape):
                raise ValueError(
                    f"{source}: weight {k!r} has shape {tuple(stored[k].shape)} in the checkpoint "
                    f"but the configuration {config} needs {tuple(v.shape)}"
                )
        net.load_state_dict(stored)
        xs = Standardizer(state["x_scaler"]["mean"].numpy(), state["x_scaler"]["std"].numpy())
        ys = Standardizer(state["y_scaler"]["mean"].numpy(), state["y_scaler"]["std"].numpy())
        if xs.mean.shape != (config.input_dim,) or ys.mean.shape != (config.n_outputs,):
            raise ValueError(
                f"{source}: scaler widths {xs.mean.shape[0]}/{ys.mean.shape[0]} do not match "
                f"input_dim {config.input_dim} / n_outputs {config.n_outputs}"
            )
        score = None if state.get("score") is None else ScoreNormalizer.from_dict(state["score"])
        return cls(net, xs, ys, score)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the checkpoint atomically (temporary file in the same folder, then rename)."""
        state = self.state_dict()
        return write_atomic(path, lambda fh: torch.save(state, fh))

    @classmethod
    def load(cls, path: str | os.PathLike, expected: RegressorConfig | None = None) -> "TraversabilityModel":
        """Read a checkpoint written by :meth:`save`; a mismatched file is refused by name."""
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
        except (OSError, RuntimeError, EOFError, pickle.UnpicklingError) as exc:
            raise ValueError(f"{path}: cannot read a checkpoint ({exc})") from exc
        if not isinstance(state, Mapping):
            raise ValueError(f"{path}: not a regressor checkpoint")
        return cls.from_state_dict(state, source=str(path), expected=expected)
