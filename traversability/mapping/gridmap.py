"""Robot-centred traversability grid map (paper Sec. III-E, "Spatial Traversability Mapping").

Per camera frame, every predicted patch footprint (four odom corners) is rasterised into
the 0.1 m grid with :func:`traversability.perception.footprints.rasterize_quads`. Overlapping patches
in one frame are combined by their first and second moments (Eq. paper_spatial_moments)::

    mu_bar_c = 1/M_c sum_j mu_j,    v_bar_c = 1/M_c sum_j (v_j + mu_j^2) - mu_bar_c^2

then one temporal update per observed cell and frame, chosen by ``GridMapConfig.temporal``:

* ``"ema"`` (the paper's; ``--paper``): an exponential update with alpha_EMA = 0.05; the first
  observation of a cell initialises it, so it keeps a share ``(1 - alpha)^(n - 1)`` of the
  cell after n frames (a third after 21), however far it was seen from;
* ``"variance"`` (the default: the generated-worlds benchmark, README "Fusion", chose it over
  ``ema`` by a rule fixed before either run): a weighted mean over every frame, each frame's observation weighted by
  ``1 / (v_bar + var_floor)`` with ``v_bar`` its epistemic score variance (per property), so
  no observation holds a fixed share and uncertain ones count less;
* ``"distance"``: weights ``1 / (1 + (d / distance_scale_m)^2)``, with ``d`` the mean planar
  camera-to-patch distance of the cell's covering patches in that frame (0 when the caller
  gives no distances);
* ``"variance_distance"``: the product of the two.

The weighted modes keep a per-cell, per-property weight sum beside the layers (local map
only; a map read from ``.npz`` resumes with weight 1 per cell observed). **EMA of the variance**: we update the mean and the
*second moment* ``s = v + mu^2`` with the same alpha and recover ``v = s - mu^2``, so the
temporal rule treats past and present frames exactly as Eq. paper_spatial_moments treats
overlapping patches (the variance also carries disagreement between frames).

Fusion (Eq. paper_traversability_fusion) is the pure function :func:`fuse_tau`
(:mod:`traversability.mapping.fusion`): ``q_p = mu_p - lambda sqrt(v_p)``,
``tau = clip(sum_{w_p>0} w_p q_p / sum_{w_p>0} w_p, 0, 1)``. Weights and lambda are
query-time arguments of :meth:`tau`; the stored ``tau`` layer uses the configured defaults.
Unobserved cells are NaN in every float layer and stay NaN through fusion; they are never lethal.

Grid convention (as in ``footprints.py``): arrays are indexed ``[ix, iy]`` with shape
``(nx, ny)``; ``origin_xy`` is the odom position of the lower corner of cell (0, 0); cell
(ix, iy) spans ``origin + [ix, ix+1) * res``. The local map's origin always lies on the
odom lattice ``k * res`` (integer k), so re-centring shifts by whole cells and a global map
anchored on the same lattice absorbs it without resampling.

This module is the map's public entry: the configuration (:mod:`~traversability.mapping.map_config`),
the fusion (:mod:`~traversability.mapping.fusion`) and the shared layer grid
(:mod:`~traversability.mapping.layered_grid`) import from here as before.
"""

from __future__ import annotations

import math
import os
from typing import Sequence

import numpy as np

from traversability.contacts.indicators import INDICATORS, W_REAL, W_SIM
from traversability.mapping.fusion import N_PROPS, as_weights, fuse_tau
from traversability.mapping.layered_grid import (
    _COUNT,
    _MEAN,
    _SEEN,
    _VAR,
    LAYER_NAMES,
    MAP_CONFIG_KEYS,
    LayeredGrid,
    empty_layers,
)
from traversability.mapping.map_config import TEMPORAL_MODES, GridMapConfig
from traversability.perception.footprints import rasterize_quads


class TraversabilityGridMap(LayeredGrid):
    """Rolling robot-centred map in odom (Sec. III-E)."""

    kind = "local"

    def __init__(self, config: GridMapConfig | None = None, center_xy: Sequence[float] = (0.0, 0.0)) -> None:
        config = GridMapConfig() if config is None else config
        n = config.cells
        super().__init__((0.0, 0.0), config.resolution_m, (n, n), config)
        self._k = self._origin_cells_for(center_xy)
        self._origin = self._k * self._res
        self._wsum = np.zeros((N_PROPS, n, n))  # temporal weight sums of the weighted modes

    def _origin_cells_for(self, center_xy: Sequence[float]) -> np.ndarray:
        c = np.asarray(center_xy, dtype=np.float64).reshape(-1)
        if c.size != 2 or not np.all(np.isfinite(c)):
            raise ValueError(f"centre must be two finite numbers, got {center_xy!r}")
        return np.floor(c / self._res).astype(np.int64) - self.config.cells // 2

    def recenter(self, x: float, y: float) -> tuple[int, int]:
        """Move the window so that (x, y) lies in its central cell; shifts by whole cells and
        keeps every value in the overlap. Returns the shift ``(dx, dy)`` in cells."""
        k = self._origin_cells_for((x, y))
        dx, dy = (int(v) for v in k - self._k)
        if dx == 0 and dy == 0:
            return 0, 0
        nx, ny = self.shape
        new = empty_layers((nx, ny))
        # old cell i becomes new cell i - dx
        ox0, ox1 = max(0, dx), min(nx, nx + dx)
        oy0, oy1 = max(0, dy), min(ny, ny + dy)
        wsum = np.zeros_like(self._wsum)
        if ox0 < ox1 and oy0 < oy1:
            new[:, ox0 - dx : ox1 - dx, oy0 - dy : oy1 - dy] = self._data[:, ox0:ox1, oy0:oy1]
            wsum[:, ox0 - dx : ox1 - dx, oy0 - dy : oy1 - dy] = self._wsum[:, ox0:ox1, oy0:oy1]
        self._data, self._wsum = new, wsum
        self._k = k
        self._origin = self._k * self._res
        return dx, dy

    def integrate_frame(
        self,
        corners_xy: np.ndarray,
        score_mean: np.ndarray,
        score_var: np.ndarray,
        stamp_s: float,
        valid: np.ndarray | None = None,
        distance_m: np.ndarray | None = None,
    ) -> int:
        """Add one frame of patch predictions; returns the number of cells updated.

        ``corners_xy`` (N, 4, 2) or (N, 4, 3) odom footprint corners (z ignored);
        ``score_mean``/``score_var`` (N, 5) normalised scores and their variances;
        ``valid`` (N,) bool; ``distance_m`` (N,) the planar camera-to-patch distances (the
        ``distance`` weights; None: 0). Patches that are invalid or have a non-finite value are
        skipped. Per cell: Eq. paper_spatial_moments over the covering patches, then the
        temporal update of ``config.temporal``.
        """
        c = np.asarray(corners_xy, dtype=np.float64)
        mu = np.asarray(score_mean, dtype=np.float64)
        var = np.asarray(score_var, dtype=np.float64)
        if c.ndim != 3 or c.shape[1] != 4 or c.shape[2] not in (2, 3):
            raise ValueError(f"corners_xy must be (N, 4, 2) or (N, 4, 3), got {c.shape}")
        n = c.shape[0]
        if mu.shape != (n, N_PROPS) or var.shape != (n, N_PROPS):
            raise ValueError(f"score_mean and score_var must be ({n}, {N_PROPS}), got {mu.shape} and {var.shape}")
        if not math.isfinite(float(stamp_s)):
            raise ValueError(f"stamp_s must be finite, got {stamp_s}")
        keep = np.all(np.isfinite(mu), axis=1) & np.all(np.isfinite(var), axis=1)
        if valid is not None:
            v = np.asarray(valid, dtype=bool)
            if v.shape != (n,):
                raise ValueError(f"valid must be ({n},), got {v.shape}")
            keep &= v
        if np.any(var[keep] < 0):
            raise ValueError("score_var has negative entries")
        idx = np.flatnonzero(keep)
        nx, ny = self.shape
        q, ix, iy = rasterize_quads(c[idx, :, :2], self._origin, self._res, (nx, ny))
        if q.size == 0:
            return 0
        flat = ix * ny + iy
        cnt = np.bincount(flat, minlength=nx * ny)
        cells = np.flatnonzero(cnt)
        lut = np.empty(nx * ny, dtype=np.int64)
        lut[cells] = np.arange(cells.size)
        k = lut[flat]
        pm = mu[idx[q]]
        w = np.concatenate([pm, var[idx[q]] + pm * pm], axis=1)  # (M, 10): mu, v + mu^2
        slot = (k[:, None] * (2 * N_PROPS) + np.arange(2 * N_PROPS)).ravel()
        sums = np.bincount(slot, weights=w.ravel(), minlength=cells.size * 2 * N_PROPS)
        sums = sums.reshape(cells.size, 2 * N_PROPS).T / cnt[cells]
        m_bar, s_bar = sums[:N_PROPS], sums[N_PROPS:]  # Eq. paper_spatial_moments (s = v + mu^2)
        d2 = self._data.reshape(len(LAYER_NAMES), -1)
        first = d2[_COUNT, cells] == 0
        m_old = d2[_MEAN, cells]
        s_old = d2[_VAR, cells] + m_old * m_old
        if self.config.temporal == "ema":
            a = self.config.ema_alpha
            m_new = np.where(first, m_bar, (1.0 - a) * m_old + a * m_bar)
            s_new = np.where(first, s_bar, (1.0 - a) * s_old + a * s_bar)
        else:
            d_cell = None
            if distance_m is not None:
                d = np.asarray(distance_m, dtype=np.float64).reshape(-1)
                if d.shape != (n,):
                    raise ValueError(f"distance_m must be ({n},), got {d.shape}")
                d_cell = np.bincount(k, weights=np.nan_to_num(d[idx[q]]), minlength=cells.size) / cnt[cells]
            w = self._frame_weights(np.maximum(s_bar - m_bar * m_bar, 0.0), d_cell)
            ws = self._wsum.reshape(N_PROPS, -1)
            w_old = np.where(first, 0.0, ws[:, cells])
            w_sum = w_old + w
            m_new = (w_old * np.where(first, 0.0, m_old) + w * m_bar) / w_sum
            s_new = (w_old * np.where(first, 0.0, s_old) + w * s_bar) / w_sum
            ws[:, cells] = w_sum
        d2[_MEAN, cells] = m_new
        d2[_VAR, cells] = np.maximum(s_new - m_new * m_new, 0.0)
        d2[_COUNT, cells] += 1.0
        d2[_SEEN, cells] = float(stamp_s)
        self._refresh_tau(cells)
        return int(cells.size)

    def _frame_weights(self, v_bar: np.ndarray, d_cell: np.ndarray | None) -> np.ndarray:
        """Temporal weights (5, cells) of one frame's observations (see the module docstring)."""
        cfg = self.config
        w = np.ones_like(v_bar)
        if cfg.temporal in ("variance", "variance_distance"):
            w = w / (v_bar + cfg.var_floor)
        if cfg.temporal in ("distance", "variance_distance") and d_cell is not None:
            w = w / (1.0 + (d_cell / cfg.distance_scale_m) ** 2)[None, :]
        return w

    @classmethod
    def load_npz(cls, path: str | os.PathLike) -> "TraversabilityGridMap":
        """Read a map written by :meth:`save_npz`."""
        layers, meta = cls._read_npz(path)
        nx, ny = layers["tau"].shape
        if nx != ny:
            raise ValueError(f"{path}: a local map is square, got {(nx, ny)}")
        res = meta["resolution_m"]
        cfg = GridMapConfig.from_dict(
            {
                "size_m": nx * res,
                "resolution_m": res,
                **{k: meta[k] for k in MAP_CONFIG_KEYS if k in meta},
            }
        )
        m = cls(cfg)
        m._k = np.round(meta["origin_xy"] / res).astype(np.int64)
        m._origin = m._k * res
        m._set_layers(layers)
        m._wsum = np.repeat((layers["count"] > 0)[None].astype(np.float64), N_PROPS, axis=0)
        return m


__all__ = [
    "INDICATORS",
    "LAYER_NAMES",
    "W_REAL",
    "W_SIM",
    "GridMapConfig",
    "LayeredGrid",
    "TEMPORAL_MODES",
    "TraversabilityGridMap",
    "as_weights",
    "empty_layers",
    "fuse_tau",
]
