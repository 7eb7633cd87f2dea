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

Fusion (Eq. paper_traversability_fusion) is the pure function :func:`fuse_tau`:
``q_p = mu_p - lambda sqrt(v_p)``, ``tau = clip(sum_{w_p>0} w_p q_p / sum_{w_p>0} w_p, 0, 1)``.
Weights and lambda are query-time arguments of :meth:`tau`; the stored ``tau`` layer uses the
configured defaults. Unobserved cells are NaN in every float layer and stay NaN through
fusion; they are never lethal.

Grid convention (as in ``footprints.py``): arrays are indexed ``[ix, iy]`` with shape
``(nx, ny)``; ``origin_xy`` is the odom position of the lower corner of cell (0, 0); cell
(ix, iy) spans ``origin + [ix, ix+1) * res``. The local map's origin always lies on the
odom lattice ``k * res`` (integer k), so re-centring shifts by whole cells and a global map
anchored on the same lattice absorbs it without resampling.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from common.atomic import write_bytes_atomic
from common.config import ConfigMixin
from common.defaults import LETHAL_TAU, MAP_RESOLUTION_M
from traversability.contacts.indicators import INDICATORS, W_REAL, W_SIM
from traversability.perception.footprints import rasterize_quads

N_PROPS = len(INDICATORS)
#: the GridMapConfig keys a map's .npz records (read back by load_npz)
MAP_CONFIG_KEYS = ("weights", "fusion_lambda", "ema_alpha", "lethal_tau", "temporal", "var_floor", "distance_scale_m")
#: the temporal update rules of :class:`GridMapConfig` (``temporal``)
TEMPORAL_MODES: tuple[str, ...] = ("ema", "variance", "distance", "variance_distance")

#: every layer of a map, in storage order


LAYER_NAMES: tuple[str, ...] = (
    tuple(f"mean_{p}" for p in INDICATORS) + tuple(f"var_{p}" for p in INDICATORS) + ("tau", "count", "last_seen_s")
)
_L = {name: i for i, name in enumerate(LAYER_NAMES)}
_MEAN = slice(0, N_PROPS)
_VAR = slice(N_PROPS, 2 * N_PROPS)
_TAU, _COUNT, _SEEN = _L["tau"], _L["count"], _L["last_seen_s"]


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
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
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
