"""The frozen per-column input and target scaler of :class:`~traversability.learning.regressor.TraversabilityModel`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Standardizer:
    """Per-column affine scaler ``(v - mean) / std``; fitted once, then frozen."""

    mean: np.ndarray
    std: np.ndarray

    def __post_init__(self) -> None:
        m = np.asarray(self.mean, dtype=np.float64).reshape(-1)
        s = np.asarray(self.std, dtype=np.float64).reshape(-1)
        if m.shape != s.shape or not np.all(np.isfinite(m)) or not np.all(s > 0):
            raise ValueError("Standardizer needs finite means and positive stds of equal length")
        object.__setattr__(self, "mean", m)
        object.__setattr__(self, "std", s)

    @classmethod
    def fit(cls, values: np.ndarray, mask: np.ndarray | None = None, min_std: float = 1e-8) -> "Standardizer":
        """Column means and stds over the entries where ``mask`` is true (and finite)."""
        v = np.asarray(values, dtype=np.float64)
        ok = np.isfinite(v) if mask is None else (np.asarray(mask, bool) & np.isfinite(v))
        n = ok.sum(axis=0)
        if np.any(n == 0):
            raise ValueError(f"Standardizer.fit: column(s) {np.flatnonzero(n == 0).tolist()} have no usable value")
        vz = np.where(ok, v, 0.0)
        mean = vz.sum(axis=0) / n
        var = (np.where(ok, v - mean, 0.0) ** 2).sum(axis=0) / n
        std = np.sqrt(var)
        return cls(mean, np.where(std > min_std, std, 1.0))

    def transform(self, v: np.ndarray) -> np.ndarray:
        return (np.asarray(v, dtype=np.float64) - self.mean) / self.std

    def inverse(self, v: np.ndarray) -> np.ndarray:
        return np.asarray(v, dtype=np.float64) * self.std + self.mean
