"""Property scores from predictions (paper, Sec. III-C, last paragraph).

Raw predictions are oriented with the sign vector (-1, +1, +1, -1, +1) so that larger
values mean better traversability, then mapped to [0, 1] by fixed 5th and 95th
percentiles of reference predictions (stored with the model). Means are clipped to
[0, 1]; variances are divided by the squared interval and not clipped, so large
uncertainty on out-of-distribution terrain survives into the map.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from traversability.contacts.indicators import SIGNS


@dataclass(frozen=True)
class ScoreNormalizer:
    """Fixed per-property percentiles ``p5`` < ``p95`` of the *oriented* reference predictions."""

    p5: tuple[float, ...]
    p95: tuple[float, ...]
    signs: tuple[int, ...] = SIGNS

    def __post_init__(self) -> None:
        p5 = tuple(float(v) for v in np.asarray(self.p5, dtype=np.float64).reshape(-1))
        p95 = tuple(float(v) for v in np.asarray(self.p95, dtype=np.float64).reshape(-1))
        signs = tuple(int(s) for s in self.signs)
        if not (len(p5) == len(p95) == len(signs)):
            raise ValueError(f"ScoreNormalizer: p5, p95 and signs have lengths {len(p5)}, {len(p95)}, {len(signs)}")
        if any(s not in (-1, 1) for s in signs):
            raise ValueError(f"ScoreNormalizer.signs must be -1 or +1, got {signs}")
        bad = [i for i, (a, b) in enumerate(zip(p5, p95)) if not (np.isfinite(a) and np.isfinite(b) and b > a)]
        if bad:
            raise ValueError(
                f"ScoreNormalizer: property(ies) {bad} need finite p5 < p95, got "
                f"p5={[p5[i] for i in bad]}, p95={[p95[i] for i in bad]}"
            )
        object.__setattr__(self, "p5", p5)
        object.__setattr__(self, "p95", p95)
        object.__setattr__(self, "signs", signs)

    @classmethod
    def from_reference(
        cls, predictions: np.ndarray, signs: tuple[int, ...] = SIGNS, min_width: float = 1e-9
    ) -> "ScoreNormalizer":
        """Percentiles of the oriented reference predictions (N, P).

        A property whose reference predictions are (nearly) constant gets an interval of
        ``min_width`` centred on them, so its scores are a step and its variances large.
        """
        pred = np.asarray(predictions, dtype=np.float64)
        if pred.ndim != 2 or pred.shape[1] != len(signs) or len(pred) == 0:
            raise ValueError(f"reference predictions must have shape (N > 0, {len(signs)}), got {pred.shape}")
        if not np.all(np.isfinite(pred)):
            raise ValueError("reference predictions contain non-finite values")
        oriented = pred * np.asarray(signs, dtype=np.float64)
        lo, hi = np.percentile(oriented, [5.0, 95.0], axis=0)
        narrow = (hi - lo) < min_width
        mid = 0.5 * (lo + hi)
        lo = np.where(narrow, mid - min_width / 2, lo)
        hi = np.where(narrow, mid + min_width / 2, hi)
        return cls(tuple(lo), tuple(hi), tuple(signs))

    @property
    def width(self) -> np.ndarray:
        return np.asarray(self.p95) - np.asarray(self.p5)

    def score(self, mean: np.ndarray) -> np.ndarray:
        """Oriented, normalised and clipped scores in [0, 1], shape as ``mean`` (..., P)."""
        mean = self._check(mean, "mean")
        oriented = mean * np.asarray(self.signs, dtype=np.float64)
        return np.clip((oriented - np.asarray(self.p5)) / self.width, 0.0, 1.0)

    def scale_variance(self, var: np.ndarray) -> np.ndarray:
        """Variances in score units: divided by the squared interval, not clipped."""
        return self._check(var, "var") / self.width**2

    def _check(self, v: np.ndarray, name: str) -> np.ndarray:
        v = np.asarray(v, dtype=np.float64)
        if v.ndim < 1 or v.shape[-1] != len(self.signs):
            raise ValueError(f"ScoreNormalizer: {name} must end in {len(self.signs)} properties, got {v.shape}")
        return v

    def to_dict(self) -> dict[str, Any]:
        return {"p5": list(self.p5), "p95": list(self.p95), "signs": list(self.signs)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "ScoreNormalizer":
        unknown = sorted(set(data) - {"p5", "p95", "signs"})
        if unknown:
            raise ValueError(f"ScoreNormalizer: unknown key(s) {unknown}")
        return cls(tuple(data["p5"]), tuple(data["p95"]), tuple(data.get("signs", SIGNS)))


__all__ = ["ScoreNormalizer"]
