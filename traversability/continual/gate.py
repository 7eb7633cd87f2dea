"""The promotion gate of guarded continual adaptation (paper, Sec. III-D).

A candidate regressor replaces the deployed one only when Eq. (paper_promotion_gate)
holds::

    J_rec(cand) < J_rec(cur) - delta_min
    J_anc(cand) <= J_anc(cur) + rho_max * max(|J_anc(cur)|, 1e-6)

where J is the confidence-weighted NIG NLL (``TraversabilityModel.nll``) on the recent
held-out block and on the strictly held-out anchor. Non-finite candidates are refused
first. The two tests can be switched off one by one, which gives the paper's ablations:
``Replay`` keeps the recent test only, ``naive`` keeps neither.

Defaults (DESIGN.md, "gate"): delta_min = 0, rho_max = 0.0015.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from common.config import ConfigMixin

#: reasons a decision can carry (the event log's ``reason`` field)

PROMOTED = "promoted"
NON_FINITE = "non_finite_candidate"
RECENT_REJECTED = "recent_not_improved"
ANCHOR_REJECTED = "anchor_degraded"
CHECKPOINT_FAILED = "checkpoint_validation_failed"
REASONS: tuple[str, ...] = (PROMOTED, NON_FINITE, RECENT_REJECTED, ANCHOR_REJECTED, CHECKPOINT_FAILED)

#: floor of the anchor tolerance's scale, Eq. (paper_promotion_gate)
ANCHOR_SCALE_FLOOR = 1e-6


@dataclass(frozen=True)
class GateConfig(ConfigMixin):
    """Thresholds and switches of Eq. (paper_promotion_gate)."""

    delta_min: float = 0.0
    rho_max: float = 0.0015
    use_recent: bool = True
    use_anchor: bool = True

    def __post_init__(self) -> None:
        for name in ("delta_min", "rho_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"GateConfig.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class GateDecision:
    """Outcome of one promotion opportunity."""

    promote: bool
    reason: str
    recent_ok: bool
    anchor_ok: bool
    anchor_limit: float

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def relative_change(j_new: float, j_old: float) -> float:
    """(J_new - J_old) / max(|J_old|, 1e-6): the scale on which the anchor test bounds a change."""
    return (float(j_new) - float(j_old)) / max(abs(float(j_old)), ANCHOR_SCALE_FLOOR)


def anchor_limit(j_anc_cur: float, rho_max: float) -> float:
    """Largest admissible candidate anchor NLL: J_anc(cur) + rho_max max(|J_anc(cur)|, 1e-6)."""
    return float(j_anc_cur) + float(rho_max) * max(abs(float(j_anc_cur)), ANCHOR_SCALE_FLOOR)


def decide(
    j_rec_cur: float,
    j_rec_cand: float,
    j_anc_cur: float,
    j_anc_cand: float,
    config: GateConfig | None = None,
    candidate_finite: bool = True,
) -> GateDecision:
    """Apply Eq. (paper_promotion_gate) to the four objective values.

    A candidate whose own objectives are not finite, or whose outputs were flagged
    non-finite (``candidate_finite=False``), is rejected whatever the switches say. The
    current model's values must be finite when the corresponding test is on (a deployed
    model with a NaN objective is a bug upstream, reported as a ``ValueError``).
    The recent test is checked before the anchor test, so a candidate failing both is
    counted as a recent rejection.
    """
    cfg = config or GateConfig()
    vals = {"j_rec_cur": j_rec_cur, "j_rec_cand": j_rec_cand, "j_anc_cur": j_anc_cur, "j_anc_cand": j_anc_cand}
    for name in (["j_rec_cur"] if cfg.use_recent else []) + (["j_anc_cur"] if cfg.use_anchor else []):
        if not math.isfinite(float(vals[name])):
            raise ValueError(f"gate: the deployed model's {name} is {vals[name]!r}; it must be finite")
    limit = anchor_limit(j_anc_cur, cfg.rho_max) if math.isfinite(float(j_anc_cur)) else math.nan
    cand_used = ([j_rec_cand] if cfg.use_recent else []) + ([j_anc_cand] if cfg.use_anchor else [])
    if not candidate_finite or not all(math.isfinite(float(v)) for v in cand_used):
        return GateDecision(False, NON_FINITE, False, False, limit)
    recent_ok = (not cfg.use_recent) or float(j_rec_cand) < float(j_rec_cur) - cfg.delta_min
    anchor_ok = (not cfg.use_anchor) or float(j_anc_cand) <= limit
    if not recent_ok:
        return GateDecision(False, RECENT_REJECTED, False, anchor_ok, limit)
    if not anchor_ok:
        return GateDecision(False, ANCHOR_REJECTED, True, False, limit)
    return GateDecision(True, PROMOTED, True, True, limit)
