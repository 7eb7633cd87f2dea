"""Settings of guarded continual adaptation, CL-P (paper, Sec. III-D), and of its ablations.

:class:`ContinualConfig` is the ``continual`` section of the experiment tree: the variant
(``clp``, ``replay``, ``naive``), the recent-block, replay and memory sizes, the candidate
optimiser and its calibration grid, and the gate's thresholds of Eq. (paper_promotion_gate)
(:meth:`ContinualConfig.gate`). :class:`traversability.continual.learner.ContinualLearner`
runs it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from common.config import ConfigMixin
from traversability.continual import gate as _gate
from traversability.learning.optimizers import OPTIMIZERS

VARIANTS: tuple[str, ...] = ("clp", "replay", "naive")


MODES: tuple[str, ...] = ("inline", "thread")
#: what a candidate replays beside its recent block (:meth:`ContinualLearner._replay`):
#: ``bounded``, Eq. (paper_replay_set), <= ``replay_max`` rows drawn from the online memory and the
#: offline samples; ``consolidate``, every row of both (a deviation from the paper's bound of 150,
#: README "Refit candidates")
REPLAY_SCOPES: tuple[str, ...] = ("bounded", "consolidate")


@dataclass(frozen=True)
class ContinualConfig(ConfigMixin):
    """Settings of the continual learner; defaults are the paper's (DESIGN.md) or ours where silent."""

    variant: str = "clp"
    mode: str = "inline"
    val_fraction: float = 0.2
    duplicate_cosine: float = 0.995
    min_recent_train: int = 50
    min_recent_val: int = 10
    replay_max: int = 150
    #: :data:`REPLAY_SCOPES`; ``consolidate`` ignores ``replay_max`` and ``offline_fraction``
    replay_scope: str = "bounded"
    memory_capacity: int = 1000
    slip_bins: int = 10
    offline_fraction: float = 0.5
    max_steps: int = 50
    #: every ``refit_every``-th update opportunity (0: never) the candidate is refitted from new
    #: parameters on the offline fit split, the whole memory and the recent block, with the
    #: offline fit's settings and early stopping on the offline model-selection split
    #: (:meth:`ContinualLearner.train_candidate`); gated like every candidate. A deviation from
    #: the paper's <= 50 steps from the deployed parameters (README "Refit candidates")
    refit_every: int = 0
    lr: float = 1e-3
    batch_size: int = 64
    lambda_e: float = 0.01
    weight_decay: float = 0.0
    #: candidate optimiser (:data:`traversability.learning.optimizers.OPTIMIZERS`) and its momentum (sgd).
    #: adamw: picked by the floor-data rule of :mod:`traversability.continual.lr_calibration`
    #: (:func:`~traversability.continual.lr_calibration.choose_optimizer`) on the quick stream's floor walk;
    #: every stream report recomputes that table on its own floor data
    optimizer: str = "adamw"
    momentum: float = 0.9
    delta_min: float = 0.0
    rho_max: float = 0.0015
    probe_size: int = 64
    seed: int = 0
    #: learning rates tried by :func:`traversability.continual.lr_calibration.calibrate_lr` (wide enough for
    #: adamw and sgd), and its null candidates per lr
    lr_grid: tuple[float, ...] = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6)
    calibration_k: int = 5
    #: target shift (floor stds) of the synthetic new surface that ranks the optimisers
    #: (:func:`traversability.continual.lr_calibration.optimizer_table`)
    informative_shift_std: float = 1.0

    def __post_init__(self) -> None:
        for f in fields(self):  # YAML may hand over numbers as text ("1e-5"): coerce, naming the key
            kind = {"int": int, "float": float}.get(str(f.type))
            if kind is not None:
                value = getattr(self, f.name)
                try:
                    coerced = kind(value)
                    if kind is int and coerced != float(value):
                        raise ValueError
                except (TypeError, ValueError):
                    raise ValueError(
                        f"ContinualConfig.{f.name} must be a{'n integer' if kind is int else ' number'}, got {value!r}"
                    ) from None
                object.__setattr__(self, f.name, coerced)
        try:
            object.__setattr__(self, "lr_grid", tuple(float(v) for v in self.lr_grid))
        except (TypeError, ValueError):
            raise ValueError(f"ContinualConfig.lr_grid must be a list of numbers, got {self.lr_grid!r}") from None
        if not self.lr_grid or not all(v > 0 and math.isfinite(v) for v in self.lr_grid):
            raise ValueError(
                f"ContinualConfig.lr_grid must be a non-empty list of finite numbers > 0, got {list(self.lr_grid)}"
            )
        for name, allowed in (
            ("variant", VARIANTS),
            ("optimizer", OPTIMIZERS),
            ("replay_scope", REPLAY_SCOPES),
            ("mode", MODES),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"ContinualConfig.{name} must be one of {list(allowed)}, got {getattr(self, name)!r}")
        if not 0.0 <= self.momentum < 1.0:
            raise ValueError(f"ContinualConfig.momentum must lie in [0, 1), got {self.momentum}")
        for name in ("val_fraction", "offline_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"ContinualConfig.{name} must lie in [0, 1], got {getattr(self, name)}")
        if not -1.0 <= self.duplicate_cosine <= 1.0:
            raise ValueError(f"ContinualConfig.duplicate_cosine must lie in [-1, 1], got {self.duplicate_cosine}")
        for name in (
            "min_recent_train",
            "min_recent_val",
            "memory_capacity",
            "slip_bins",
            "max_steps",
            "batch_size",
            "probe_size",
            "calibration_k",
        ):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"ContinualConfig.{name} must be >= 1, got {getattr(self, name)}")
        for name in ("replay_max", "refit_every"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"ContinualConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not self.informative_shift_std > 0:
            raise ValueError(f"ContinualConfig.informative_shift_std must be > 0, got {self.informative_shift_std}")
        if not (self.lr > 0 and self.lambda_e >= 0 and self.weight_decay >= 0):  # NaN fails each
            raise ValueError(
                f"ContinualConfig needs lr > 0, lambda_e >= 0, weight_decay >= 0; got "
                f"{self.lr}, {self.lambda_e}, {self.weight_decay}"
            )
        self.gate()  # validates delta_min and rho_max

    def gate(self) -> _gate.GateConfig:
        """The gate of this variant (Eq. paper_promotion_gate, switched per ablation)."""
        return _gate.GateConfig(
            delta_min=self.delta_min,
            rho_max=self.rho_max,
            use_recent=self.variant != "naive",
            use_anchor=self.variant == "clp",
        )

    @property
    def uses_replay(self) -> bool:
        return self.variant != "naive"
