"""Global traversability map for planning (issue 7, item 3).

Accumulates the rolling window of :class:`~traversability.mapping.gridmap.TraversabilityGridMap`
in the scenario's frame: each :meth:`GlobalTraversabilityMap.absorb` copies the window's
*observed* cells (every layer) into the global grid; cells that have left the window keep
the last values they had in it. The global grid must sit on the same lattice as the local
one (its ``origin_xy`` a whole number of cells from the local origin, e.g. the scenario
corner (0, 0) with 0.1 m cells), so no resampling happens.
"""

from __future__ import annotations

import math
import os
from typing import Sequence

import numpy as np

from traversability.mapping.gridmap import (
    _COUNT,
    LAYER_NAMES,
    MAP_CONFIG_KEYS,
    GridMapConfig,
    LayeredGrid,
    TraversabilityGridMap,
)


class GlobalTraversabilityMap(LayeredGrid):
    """A fixed grid over the scenario, fed from the rolling local map."""

    kind = "global"

    def __init__(
        self,
        origin_xy: Sequence[float],
        size_xy_m: Sequence[float],
        resolution_m: float = 0.1,
        config: GridMapConfig | None = None,
    ) -> None:
        res = float(resolution_m)
        if not (math.isfinite(res) and res > 0):
            raise ValueError(f"resolution_m must be positive, got {resolution_m}")
        o = np.asarray(origin_xy, dtype=np.float64).reshape(-1)
        s = np.asarray(size_xy_m, dtype=np.float64).reshape(-1)
        if o.size != 2 or not np.all(np.isfinite(o)):
            raise ValueError(f"origin_xy must be two finite numbers, got {origin_xy!r}")
        if s.size != 2 or not np.all(np.isfinite(s)) or np.any(s <= 0):
            raise ValueError(f"size_xy_m must be two positive numbers, got {size_xy_m!r}")
        shape = tuple(int(math.ceil(v / res - 1e-9)) for v in s)
        cfg = GridMapConfig(resolution_m=res) if config is None else config
        if abs(cfg.resolution_m - res) > 1e-12:
            raise ValueError(f"config.resolution_m {cfg.resolution_m} differs from resolution_m {res}")
        super().__init__(o, res, shape, cfg)

    def _offset_cells(self, local: LayeredGrid) -> tuple[int, int]:
        if abs(local.resolution_m - self._res) > 1e-9 * self._res:
            raise ValueError(f"local map resolution {local.resolution_m} differs from the global {self._res}")
        off = (local.origin_xy - self._origin) / self._res
        r = np.round(off)
        if np.any(np.abs(off - r) > 1e-6):
            raise ValueError(
                f"local origin {local.origin_xy.tolist()} is not on the global lattice "
                f"(origin {self._origin.tolist()}, {self._res} m cells)"
            )
        return int(r[0]), int(r[1])

    def absorb(self, local: TraversabilityGridMap) -> int:
        """Copy the local window's observed cells (all layers) into the global grid and
        refresh their ``tau`` with this map's fusion defaults; returns cells copied."""
        ox, oy = self._offset_cells(local)
        gnx, gny = self.shape
        lnx, lny = local.shape
        gx0, gx1 = max(0, ox), min(gnx, ox + lnx)
        gy0, gy1 = max(0, oy), min(gny, oy + lny)
        if gx0 >= gx1 or gy0 >= gy1:
            return 0
        src = local._data[:, gx0 - ox : gx1 - ox, gy0 - oy : gy1 - oy]
        seen = src[_COUNT] > 0
        if not seen.any():
            return 0
        dst = self._data[:, gx0:gx1, gy0:gy1]
        dst[:, seen] = src[:, seen]
        flat = (np.nonzero(seen)[0] + gx0) * gny + (np.nonzero(seen)[1] + gy0)
        self._refresh_tau(flat)
        return int(seen.sum())

    @classmethod
    def load_npz(cls, path: str | os.PathLike) -> "GlobalTraversabilityMap":
        """Read a map written by :meth:`save_npz`."""
        layers, meta = cls._read_npz(path)
        res = meta["resolution_m"]
        nx, ny = layers["tau"].shape
        cfg = GridMapConfig.from_dict(
            {
                "resolution_m": res,
                **{k: meta[k] for k in MAP_CONFIG_KEYS if k in meta},
            }
        )
        m = cls(meta["origin_xy"], (nx * res, ny * res), res, cfg)
        m._set_layers(layers)
        return m


__all__ = ["GlobalTraversabilityMap", "LAYER_NAMES"]
