"""Traversability from the five outcome scores (paper Sec. III-E, Eq. paper_traversability_fusion).

:func:`fuse_tau` is a pure function: ``q_p = mu_p - lambda sqrt(v_p)``,
``tau = clip(sum_{w_p>0} w_p q_p / sum_{w_p>0} w_p, 0, 1)``, with ``mu_p``/``v_p`` the score
means and variances of property p. :func:`as_weights` and ``_check_lambda`` validate its
weights and lambda (also for :class:`~traversability.mapping.map_config.GridMapConfig`).
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from traversability.contacts.indicators import INDICATORS, W_SIM

N_PROPS = len(INDICATORS)


def as_weights(weights: Sequence[float] | Mapping[str, float]) -> np.ndarray:
    """Validate fusion weights: 5 numbers in ``INDICATORS`` order, or ``{property: w}``
    (missing properties get 0). Non-negative, finite, at least one positive."""
    if isinstance(weights, Mapping):
        unknown = sorted(set(weights) - set(INDICATORS))
        if unknown:
            raise ValueError(f"weights: unknown property name(s) {unknown}; known: {list(INDICATORS)}")
        w = np.array([float(weights.get(p, 0.0)) for p in INDICATORS])
    else:
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.size != N_PROPS:
            raise ValueError(f"weights must have {N_PROPS} entries ({list(INDICATORS)}), got {w.size}")
    if not np.all(np.isfinite(w)) or np.any(w < 0) or not np.any(w > 0):
        raise ValueError(f"weights must be finite, >= 0 and not all zero, got {w.tolist()}")
    return w


def _check_lambda(fusion_lambda: float) -> float:
    lam = float(fusion_lambda)
    if not math.isfinite(lam) or lam < 0:
        raise ValueError(f"fusion_lambda must be finite and >= 0, got {fusion_lambda}")
    return lam


def fuse_tau(
    means: np.ndarray,
    variances: np.ndarray,
    weights: Sequence[float] | Mapping[str, float] = W_SIM,
    fusion_lambda: float = 0.15,
    axis: int = 0,
) -> np.ndarray:
    """Traversability from property scores, Eq. paper_traversability_fusion.

    ``means`` and ``variances`` share a shape whose ``axis`` has the 5 properties
    (normalised score units, higher = better). Properties with ``w_p = 0`` are ignored,
    even where unknown; a NaN in an active property gives NaN. Negative variances (round-off)
    count as 0.
    """
    m = np.asarray(means, dtype=np.float64)
    v = np.asarray(variances, dtype=np.float64)
    if m.shape != v.shape:
        raise ValueError(f"means {m.shape} and variances {v.shape} differ in shape")
    if m.ndim == 0 or m.shape[axis] != N_PROPS:
        raise ValueError(f"axis {axis} of means must have {N_PROPS} properties, shape is {m.shape}")
    w = as_weights(weights)
    lam = _check_lambda(fusion_lambda)
    m, v = np.moveaxis(m, axis, 0), np.moveaxis(v, axis, 0)
    act = np.flatnonzero(w > 0)
    q = m[act] - lam * np.sqrt(np.maximum(v[act], 0.0))
    tau = np.tensordot(w[act], q, axes=1) / w[act].sum()
    return np.clip(tau, 0.0, 1.0)
