"""Layers side by side on one grid (paper Sec. III-E): the layer layout, fusion queries and
``.npz`` I/O shared by the local (:mod:`traversability.mapping.gridmap`) and global
(:mod:`traversability.mapping.global_map`) maps.

Unobserved cells are NaN in every float layer and stay NaN through fusion
(:func:`~traversability.mapping.fusion.fuse_tau`); they are never lethal. Arrays are indexed
``[ix, iy]`` with shape ``(nx, ny)``; ``origin_xy`` is the odom position of the lower corner of
cell (0, 0); cell (ix, iy) spans ``origin + [ix, ix+1) * res``.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from common.atomic import write_bytes_atomic
from traversability.contacts.indicators import INDICATORS
from traversability.mapping.fusion import N_PROPS, fuse_tau
from traversability.mapping.map_config import GridMapConfig

#: the GridMapConfig keys a map's .npz records (read back by load_npz)
MAP_CONFIG_KEYS = ("weights", "fusion_lambda", "ema_alpha", "lethal_tau", "temporal", "var_floor", "distance_scale_m")

#: every layer of a map, in storage order
LAYER_NAMES: tuple[str, ...] = (
    tuple(f"mean_{p}" for p in INDICATORS) + tuple(f"var_{p}" for p in INDICATORS) + ("tau", "count", "last_seen_s")
)
_L = {name: i for i, name in enumerate(LAYER_NAMES)}
_MEAN = slice(0, N_PROPS)
_VAR = slice(N_PROPS, 2 * N_PROPS)
_TAU, _COUNT, _SEEN = _L["tau"], _L["count"], _L["last_seen_s"]


def empty_layers(shape: tuple[int, int]) -> np.ndarray:
    """A stack of all layers, unknown everywhere: NaN, with ``count`` 0."""
    data = np.full((len(LAYER_NAMES),) + tuple(shape), np.nan)
    data[_COUNT] = 0.0
    return data


class LayeredGrid:
    """Layers side by side on one grid, with fusion queries and ``.npz`` I/O (shared base)."""

    kind = "layers"

    def __init__(
        self, origin_xy: Sequence[float], resolution_m: float, shape: tuple[int, int], config: GridMapConfig
    ) -> None:
        self.config = config
        self._origin = np.array([float(origin_xy[0]), float(origin_xy[1])])
        self._res = float(resolution_m)
        self._data = empty_layers((int(shape[0]), int(shape[1])))

    @property
    def origin_xy(self) -> np.ndarray:
        """Odom (x, y) of the lower corner of cell (0, 0)."""
        return self._origin.copy()

    @property
    def resolution_m(self) -> float:
        return self._res

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self._data.shape[1]), int(self._data.shape[2]))

    @property
    def layer_names(self) -> tuple[str, ...]:
        return LAYER_NAMES

    def layer(self, name: str) -> np.ndarray:
        """A copy of one layer, (nx, ny)."""
        if name not in _L:
            raise KeyError(f"unknown layer {name!r}; layers are {list(LAYER_NAMES)}")
        return self._data[_L[name]].copy()

    @property
    def layers(self) -> dict[str, np.ndarray]:
        """Copies of every layer by name."""
        return {name: self._data[i].copy() for i, name in enumerate(LAYER_NAMES)}

    @property
    def observed(self) -> np.ndarray:
        """Cells observed at least once, bool (nx, ny)."""
        return self._data[_COUNT] > 0

    def tau(
        self, weights: Sequence[float] | Mapping[str, float] | None = None, fusion_lambda: float | None = None
    ) -> np.ndarray:
        """Traversability (Eq. paper_traversability_fusion) recomputed from the stored
        property layers; with no arguments, the stored ``tau`` layer (configured defaults)."""
        if weights is None and fusion_lambda is None:
            return self._data[_TAU].copy()
        w = self.config.weights if weights is None else weights
        lam = self.config.fusion_lambda if fusion_lambda is None else fusion_lambda
        return fuse_tau(self._data[_MEAN], self._data[_VAR], w, lam, axis=0)

    def lethal_mask(
        self,
        threshold: float | None = None,
        weights: Sequence[float] | Mapping[str, float] | None = None,
        fusion_lambda: float | None = None,
    ) -> np.ndarray:
        """Observed cells with tau below ``threshold`` (default ``config.lethal_tau``)."""
        thr = self.config.lethal_tau if threshold is None else float(threshold)
        if not (0.0 <= thr <= 1.0):
            raise ValueError(f"lethal threshold must be in [0, 1], got {threshold}")
        t = self.tau(weights, fusion_lambda)
        return np.isfinite(t) & (t < thr)

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Cell indices ``(ix, iy, inside)`` of odom points (..., 2)."""
        p = np.asarray(xy, dtype=np.float64)
        ix = np.floor((p[..., 0] - self._origin[0]) / self._res).astype(np.int64)
        iy = np.floor((p[..., 1] - self._origin[1]) / self._res).astype(np.int64)
        nx, ny = self.shape
        return ix, iy, (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)

    def _refresh_tau(self, flat_cells: np.ndarray | None = None) -> None:
        d2 = self._data.reshape(len(LAYER_NAMES), -1)
        sel = slice(None) if flat_cells is None else flat_cells
        d2[_TAU, sel] = fuse_tau(d2[_MEAN, sel], d2[_VAR, sel], self.config.weights, self.config.fusion_lambda, axis=0)

    def save_npz(self, path: str | os.PathLike) -> Path:
        """Write every layer, ``tau``, ``lethal`` (bool), the geometry and the fusion
        defaults to one ``.npz`` (atomically; the name is kept as given)."""
        arrays: dict[str, np.ndarray] = {name: self._data[i] for i, name in enumerate(LAYER_NAMES)}
        arrays.update(
            origin_xy=self._origin,
            resolution_m=np.float64(self._res),
            lethal=self.lethal_mask(),
            kind=np.str_(self.kind),
            layer_names=np.array(LAYER_NAMES),
            weights=np.array(self.config.weights),
            fusion_lambda=np.float64(self.config.fusion_lambda),
            ema_alpha=np.float64(self.config.ema_alpha),
            lethal_tau=np.float64(self.config.lethal_tau),
            temporal=np.str_(self.config.temporal),
            var_floor=np.float64(self.config.var_floor),
            distance_scale_m=np.float64(self.config.distance_scale_m),
        )
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        return write_bytes_atomic(path, buf.getvalue())

    @staticmethod
    def _read_npz(path: str | os.PathLike) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        with np.load(path, allow_pickle=False) as z:
            missing = [k for k in LAYER_NAMES + ("origin_xy", "resolution_m") if k not in z.files]
            if missing:
                raise ValueError(f"{path}: not a traversability map, missing {missing}")
            layers = {k: np.asarray(z[k], dtype=np.float64) for k in LAYER_NAMES}
            meta = {"origin_xy": np.asarray(z["origin_xy"], dtype=np.float64), "resolution_m": float(z["resolution_m"])}
            for k in MAP_CONFIG_KEYS:
                if k in z.files:
                    meta[k] = z[k].tolist()
        return layers, meta

    def _set_layers(self, layers: Mapping[str, np.ndarray]) -> None:
        for name, arr in layers.items():
            if arr.shape != self.shape:
                raise ValueError(f"layer {name!r} is {arr.shape}, the map is {self.shape}")
            self._data[_L[name]] = arr
