"""Configuration of the traversability grid maps (paper Sec. III-E): geometry, temporal update and
fusion defaults. The temporal update rules (``TEMPORAL_MODES``) are described in
:mod:`traversability.mapping.gridmap`; fusion (Eq. paper_traversability_fusion) in
:mod:`traversability.mapping.fusion`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from common.config import ConfigMixin
from common.defaults import LETHAL_TAU, MAP_RESOLUTION_M
from traversability.contacts.indicators import W_SIM
from traversability.mapping.fusion import _check_lambda, as_weights

#: the temporal update rules of :class:`GridMapConfig` (``temporal``)
TEMPORAL_MODES: tuple[str, ...] = ("ema", "variance", "distance", "variance_distance")


@dataclass(frozen=True)
class GridMapConfig(ConfigMixin):
    """Map geometry, temporal update and fusion defaults (DESIGN.md, Sec. III-E)."""

    size_m: float = 15.0
    resolution_m: float = MAP_RESOLUTION_M
    ema_alpha: float = 0.05
    fusion_lambda: float = 0.15
    weights: tuple[float, ...] = W_SIM
    #: cells with tau below this are exported as lethal
    lethal_tau: float = LETHAL_TAU
    #: temporal update per cell and frame: one of TEMPORAL_MODES ("ema" = the paper's; "variance"
    #: the default, chosen by the generated-worlds benchmark, README "Fusion")
    temporal: str = "variance"
    #: added to the epistemic score variance in the "variance" weights (keeps them finite)
    var_floor: float = 1e-4
    #: distance at which the "distance" weight halves; 2.5 m = the reach of the association's
    #: training views (5 s at 0.5 m/s: `collect --views 8` records none farther, see `train`'s
    #: distance diagnosis), so patches seen farther than any training view count less
    distance_scale_m: float = 2.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.size_m) and self.size_m > 0):
            raise ValueError(f"GridMapConfig.size_m must be positive, got {self.size_m}")
        if not (math.isfinite(self.resolution_m) and self.resolution_m > 0):
            raise ValueError(f"GridMapConfig.resolution_m must be positive, got {self.resolution_m}")
        n = self.size_m / self.resolution_m
        if not math.isfinite(n) or abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ValueError(
                f"GridMapConfig.size_m ({self.size_m}) must be a whole number of "
                f"cells of resolution_m ({self.resolution_m})"
            )
        if not (0.0 < self.ema_alpha <= 1.0):
            raise ValueError(f"GridMapConfig.ema_alpha must be in (0, 1], got {self.ema_alpha}")
        _check_lambda(self.fusion_lambda)
        object.__setattr__(self, "weights", tuple(float(x) for x in as_weights(self.weights)))
        if not (0.0 <= self.lethal_tau <= 1.0):
            raise ValueError(f"GridMapConfig.lethal_tau must be in [0, 1], got {self.lethal_tau}")
        if self.temporal not in TEMPORAL_MODES:
            raise ValueError(f"GridMapConfig.temporal must be one of {list(TEMPORAL_MODES)}, got {self.temporal!r}")
        for key in ("var_floor", "distance_scale_m"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"GridMapConfig.{key} must be positive, got {v}")

    @property
    def cells(self) -> int:
        """Cells along each side."""
        return int(round(self.size_m / self.resolution_m))
