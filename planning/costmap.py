"""A planning costmap built from traversability layers (tau).

Conventions (the same as ``traversability/perception/footprints.py``): arrays are indexed ``[ix, iy]``
with shape ``(nx, ny)``; ``origin_xy`` is the odom position of the lower corner of cell
(0, 0); cell (ix, iy) spans ``origin + [ix, ix + 1) * resolution_m`` along x and likewise
along y.

Cell costs are normalised to [0, 1] (SMAC's ``cell cost / 252``): ``1 - tau`` on known
cells, ``CostmapConfig.unknown_cost`` where tau is NaN (unknown is traversable, never
"safe"), and lethal where tau is below ``lethal_tau``, where the optional ``lethal`` mask is
set, or off the map. The robot's footprint (the Go2's body, about 0.70 x 0.31 m) is checked
as an oriented rectangle: for each of ``footprint_bins`` heading bins the lethal mask is
dilated by the cells the rectangle can cover over that bin, so a lookup per pose answers
"does the footprint touch a lethal cell or leave the world" (approximately: see
:meth:`Costmap.footprint_offsets`).

Lethal cells come in two kinds: *hard* ones (walls, the optional ``lethal`` mask) and *learned*
ones (tau below ``lethal_tau``, :attr:`Costmap.soft_lethal`). Learned scores are costs, never
walls, under the robot's own footprint: :meth:`Costmap.soften` turns the learned-lethal cells
of a region into cells of the highest cost (1), which is what the navigator's recoveries
(:mod:`planning.recovery`) do around the robot; hard cells are never softened.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from common.checks import check_positive
from common.config import ConfigMixin
from common.defaults import LETHAL_TAU
from planning.footprint_stack import FootprintCoverage

#: (config, resolution, bin) -> footprint cell offsets (see :meth:`Costmap.footprint_offsets`)
_FOOTPRINT_OFFSETS: dict[tuple[Any, float, int], tuple[np.ndarray, np.ndarray]] = {}
#: (config, resolution, shape, pad) -> the footprint stack of the latest costmap of that
#: geometry, with its coverage counts (see :meth:`Costmap.footprint_lethal_stack`)
_COVERAGE: dict[tuple[Any, float, tuple[int, int], int], FootprintCoverage] = {}


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class CostmapConfig(ConfigMixin):
    """How tau becomes cost, and the footprint checked against lethal cells."""

    unknown_cost: float = 0.5  #: normalised cost of unknown (NaN) cells
    lethal_tau: float = LETHAL_TAU  #: tau strictly below this is lethal
    use_footprint: bool = True  #: False: check the centre cell only (a point robot)
    footprint_length_m: float = 0.70  #: along the base's x axis
    footprint_width_m: float = 0.31  #: along the base's y axis
    footprint_padding_m: float = 0.0  #: added on every side
    footprint_bins: int = 32  #: heading bins for the oriented-rectangle check
    #: each cell takes the highest cost within this radius (0: SMAC's centre-cell cost); e.g. 0.2 m
    #: keeps a Go2's feet (about 0.19 m either side of the centre line) off costly ground
    cost_inflation_m: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.unknown_cost <= 1.0:
            raise ValueError(f"CostmapConfig.unknown_cost must lie in [0, 1], got {self.unknown_cost}")
        if not 0.0 <= self.lethal_tau <= 1.0:
            raise ValueError(f"CostmapConfig.lethal_tau must lie in [0, 1], got {self.lethal_tau}")
        for key in ("footprint_length_m", "footprint_width_m"):
            check_positive("CostmapConfig", key, getattr(self, key))
        if not self.footprint_padding_m >= 0:
            raise ValueError(f"CostmapConfig.footprint_padding_m must be >= 0, got {self.footprint_padding_m}")
        if not self.cost_inflation_m >= 0:
            raise ValueError(f"CostmapConfig.cost_inflation_m must be >= 0, got {self.cost_inflation_m}")
        if int(self.footprint_bins) != self.footprint_bins or self.footprint_bins < 1:
            raise ValueError(f"CostmapConfig.footprint_bins must be a positive integer, got {self.footprint_bins}")


class Costmap:
    """Normalised cell costs in [0, 1] and a lethal mask, both ``(nx, ny)`` indexed ``[ix, iy]``."""

    def __init__(
        self,
        cost: np.ndarray,
        lethal: np.ndarray,
        origin_xy: Any,
        resolution_m: float,
        config: CostmapConfig | None = None,
        soft_lethal: np.ndarray | None = None,
    ) -> None:
        cost = np.asarray(cost, dtype=np.float64)
        lethal = np.asarray(lethal, dtype=bool)
        if cost.ndim != 2 or cost.shape[0] < 1 or cost.shape[1] < 1:
            raise ValueError(f"cost must be a non-empty 2-D array (nx, ny), got shape {cost.shape}")
        if lethal.shape != cost.shape:
            raise ValueError(f"lethal mask has shape {lethal.shape}, cost has {cost.shape}")
        if not np.all(np.isfinite(cost[~lethal])) or np.any((cost[~lethal] < 0) | (cost[~lethal] > 1)):
            raise ValueError("cost of non-lethal cells must be finite and lie in [0, 1]")
        origin = np.asarray(origin_xy, dtype=np.float64).reshape(-1)
        if origin.shape != (2,) or not np.all(np.isfinite(origin)):
            raise ValueError(f"origin_xy must be two finite numbers, got {origin_xy!r}")
        check_positive("Costmap", "resolution_m", resolution_m)
        self.cost = cost.copy()
        self.cost[lethal] = 1.0
        self.cost.setflags(write=False)
        self.lethal = lethal.copy()
        self.lethal.setflags(write=False)
        soft = np.zeros_like(lethal) if soft_lethal is None else np.asarray(soft_lethal, dtype=bool)
        if soft.shape != lethal.shape:
            raise ValueError(f"soft_lethal mask has shape {soft.shape}, cost has {cost.shape}")
        #: lethal cells that are lethal only by a learned score (a subset of ``lethal``)
        self.soft_lethal = _readonly(soft & lethal)
        self.origin_xy = origin
        self.resolution_m = float(resolution_m)
        self.config = config or CostmapConfig()
        self._stacks: dict[int, np.ndarray] = {}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_tau(
        cls,
        tau: np.ndarray,
        origin_xy: Any,
        resolution_m: float,
        config: CostmapConfig | None = None,
        lethal: np.ndarray | None = None,
    ) -> "Costmap":
        """Costmap from a tau layer ``(nx, ny)`` (NaN = unknown) and an optional lethal mask."""
        config = config or CostmapConfig()
        tau = np.asarray(tau, dtype=np.float64)
        if tau.ndim != 2:
            raise ValueError(f"tau must be a 2-D array indexed [ix, iy], got shape {tau.shape}")
        known = ~np.isnan(tau)  # +-inf is known, and out of range
        if np.any(known & ~((tau >= 0) & (tau <= 1))):
            raise ValueError("tau must lie in [0, 1] (NaN marks unknown cells)")
        cost = np.where(known, 1.0 - np.where(known, tau, 0.0), config.unknown_cost)
        dead = known & (tau < config.lethal_tau)
        soft = dead
        if lethal is not None:
            lethal = np.asarray(lethal, dtype=bool)
            if lethal.shape != tau.shape:
                raise ValueError(f"lethal mask has shape {lethal.shape}, tau has {tau.shape}")
            dead = dead | lethal
            soft = soft & ~lethal
        if config.cost_inflation_m > 0:
            from scipy import ndimage

            r = int(math.floor(config.cost_inflation_m / resolution_m + 1e-9))
            if r > 0:
                u = np.arange(-r, r + 1)
                disc = (u[:, None] ** 2 + u[None, :] ** 2) <= r * r
                cost = ndimage.maximum_filter(np.where(dead, 0.0, cost), footprint=disc, mode="nearest")
        return cls(cost, dead, origin_xy, resolution_m, config, soft_lethal=soft)

    def soften(self, region: np.ndarray) -> "Costmap":
        """This costmap with the learned-lethal cells inside ``region`` (bool ``(nx, ny)``) made
        passable at the highest cost (1); hard-lethal cells stay lethal. Returns ``self`` when
        the region holds no learned-lethal cell."""
        region = np.asarray(region, dtype=bool)
        if region.shape != self.shape:
            raise ValueError(f"region has shape {region.shape}, the costmap {self.shape}")
        freed = region & self.soft_lethal
        if not freed.any():
            return self
        cost = self.cost.copy()
        cost[freed] = 1.0
        return Costmap(
            cost, self.lethal & ~freed, self.origin_xy, self.resolution_m, self.config, self.soft_lethal & ~freed
        )

    @property
    def hard_lethal(self) -> np.ndarray:
        """Lethal cells that no recovery may soften (walls, the given ``lethal`` mask)."""
        return self.lethal & ~self.soft_lethal

    def footprint_mask(self, poses: Any) -> np.ndarray:
        """Bool ``(nx, ny)``: the cells the footprints at ``poses`` (N, 3) can touch (the offsets of
        :meth:`footprint_offsets`, clipped to the map)."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(self.shape, dtype=bool)
        ix, iy = self.world_to_cell(poses[:, 0], poses[:, 1])
        for b, cx, cy in zip(self.footprint_bin(poses[:, 2]).tolist(), ix.tolist(), iy.tolist()):
            dx, dy = self.footprint_offsets(b)
            x, y = cx + dx, cy + dy
            keep = (x >= 0) & (y >= 0) & (x < self.shape[0]) & (y < self.shape[1])
            out[x[keep], y[keep]] = True
        return out

    def disc_mask(self, x: float, y: float, radius_m: float) -> np.ndarray:
        """Bool ``(nx, ny)``: cells whose centre lies within ``radius_m`` of odom point (x, y)."""
        cx, cy = self.cell_center(np.arange(self.shape[0]), np.arange(self.shape[1]))
        return (cx[:, None] - x) ** 2 + (cy[None, :] - y) ** 2 <= radius_m**2

    @classmethod
    def load_npz(cls, path: str | os.PathLike, config: CostmapConfig | None = None) -> "Costmap":
        """Read ``tau``, ``origin_xy``, ``resolution_m`` (and optional ``lethal``) from an npz file."""
        with np.load(path) as data:
            missing = [k for k in ("tau", "origin_xy", "resolution_m") if k not in data.files]
            if missing:
                raise ValueError(f"{os.fspath(path)}: missing key(s) {missing}; found {sorted(data.files)}")
            lethal = data["lethal"] if "lethal" in data.files else None
            return cls.from_tau(data["tau"], data["origin_xy"], float(data["resolution_m"]), config, lethal)

    # ------------------------------------------------------------------ geometry
    @property
    def shape(self) -> tuple[int, int]:
        """``(nx, ny)``."""
        return self.cost.shape  # type: ignore[return-value]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of the map in odom."""
        nx, ny = self.shape
        x0, y0 = self.origin_xy
        return x0, x0 + nx * self.resolution_m, y0, y0 + ny * self.resolution_m

    def world_to_cell(self, x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
        """Cell indices (floor) of odom points; may lie outside the map."""
        ix = np.floor((np.asarray(x, dtype=np.float64) - self.origin_xy[0]) / self.resolution_m).astype(np.int64)
        iy = np.floor((np.asarray(y, dtype=np.float64) - self.origin_xy[1]) / self.resolution_m).astype(np.int64)
        return ix, iy

    def cell_center(self, ix: Any, iy: Any) -> tuple[np.ndarray, np.ndarray]:
        """Odom coordinates of cell centres."""
        r = self.resolution_m
        return (self.origin_xy[0] + (np.asarray(ix) + 0.5) * r, self.origin_xy[1] + (np.asarray(iy) + 0.5) * r)

    def in_bounds(self, x: Any, y: Any) -> np.ndarray:
        """True where an odom point lies on the map."""
        ix, iy = self.world_to_cell(x, y)
        return (ix >= 0) & (iy >= 0) & (ix < self.shape[0]) & (iy < self.shape[1])

    def cost_at(self, x: Any, y: Any) -> np.ndarray:
        """Normalised cost of the cells under odom points; ``inf`` where lethal or off the map."""
        ix, iy = self.world_to_cell(x, y)
        ok = (ix >= 0) & (iy >= 0) & (ix < self.shape[0]) & (iy < self.shape[1])
        cx, cy = np.where(ok, ix, 0), np.where(ok, iy, 0)
        out = np.where(self.lethal[cx, cy], np.inf, self.cost[cx, cy])
        return np.where(ok, out, np.inf)

    # ------------------------------------------------------------------ footprint
    def footprint_bin(self, yaw: Any) -> np.ndarray:
        """Footprint heading bin of yaw angles (bin b is centred on ``2 pi b / bins``)."""
        n = self.config.footprint_bins
        return (np.round(np.asarray(yaw, dtype=np.float64) / (2 * math.pi) * n).astype(np.int64)) % n

    def footprint_offsets(self, bin_index: int) -> tuple[np.ndarray, np.ndarray]:
        """Cell offsets a footprint centred in a cell can touch over heading bin ``bin_index``.

        The rectangle is grown by half a cell on every side along the body's axes (for the pose
        lying anywhere in its cell), sampled every third of a cell and at five yaws across the bin.
        That is approximate, not a proof of clearance: a pose near its cell's corner displaces the
        body by up to r / sqrt(2) along a body axis at 45 degrees, so the rectangle can reach up to
        (sqrt(2) - 1) r / 2 (about a fifth of a cell) past the grown one, and the sampling can miss
        a cell the rectangle only grazes. Where a strict check matters, ``footprint_padding_m`` adds
        the margin. The offsets depend on the configuration and resolution only: they are computed
        once per process (read-only arrays), not once per costmap.
        """
        key = (self.config, self.resolution_m, int(bin_index))
        if key not in _FOOTPRINT_OFFSETS:
            _FOOTPRINT_OFFSETS[key] = self._footprint_offsets(int(bin_index))
        return _FOOTPRINT_OFFSETS[key]

    def _footprint_offsets(self, bin_index: int) -> tuple[np.ndarray, np.ndarray]:
        cfg, r = self.config, self.resolution_m
        if not cfg.use_footprint:
            return _readonly(np.zeros(1, np.int64)), _readonly(np.zeros(1, np.int64))
        half_l = cfg.footprint_length_m / 2 + cfg.footprint_padding_m + r / 2
        half_w = cfg.footprint_width_m / 2 + cfg.footprint_padding_m + r / 2
        step = r / 3.0
        u = np.linspace(-half_l, half_l, max(2, int(math.ceil(2 * half_l / step)) + 1))
        v = np.linspace(-half_w, half_w, max(2, int(math.ceil(2 * half_w / step)) + 1))
        uu, vv = (a.reshape(-1) for a in np.meshgrid(u, v, indexing="ij"))
        width = 2 * math.pi / cfg.footprint_bins
        centre = bin_index * width
        cells = set()
        for yaw in np.linspace(centre - width / 2, centre + width / 2, 5):
            c, s = math.cos(yaw), math.sin(yaw)
            px, py = c * uu - s * vv, s * uu + c * vv
            # offsets from the centre of the cell holding the pose
            dx = np.floor(px / r + 0.5).astype(np.int64)
            dy = np.floor(py / r + 0.5).astype(np.int64)
            cells.update(zip(dx.tolist(), dy.tolist()))
        arr = np.array(sorted(cells), dtype=np.int64)
        return _readonly(arr[:, 0].copy()), _readonly(arr[:, 1].copy())

    def footprint_lethal_stack(self, pad: int = 0) -> np.ndarray:
        """``(bins, nx + 2 pad, ny + 2 pad)`` bool: the footprint at a cell and bin hits lethal or leaves the map.

        Cell (ix, iy) of the map is at ``[b, ix + pad, iy + pad]``; the padding ring is lethal.
        The stack depends on the lethal mask, the shape, the resolution and the footprint only.
        The latest stack of each geometry is kept (:mod:`planning.footprint_stack`): a costmap
        with the same lethal cells (a replan's new costmap, where only costs changed) shares
        its read-only stack, and one whose lethal cells differ updates it by the changed cells.
        """
        if pad < 0:
            raise ValueError(f"pad must be >= 0, got {pad}")
        if pad in self._stacks:
            return self._stacks[pad]
        key = (self.config, self.resolution_m, self.shape, pad)
        coverage = _COVERAGE.get(key)
        if coverage is None:
            if len(_COVERAGE) >= 4:
                _COVERAGE.clear()
            offsets = [self.footprint_offsets(b) for b in range(self.config.footprint_bins)]
            coverage = _COVERAGE[key] = FootprintCoverage(self.shape, pad, offsets)
        out = self._stacks[pad] = coverage.stack_for(self.lethal)
        return out

    def pose_lethal(self, x: Any, y: Any, yaw: Any) -> np.ndarray:
        """True where the footprint at an odom pose touches a lethal cell or leaves the map."""
        if 0 not in self._stacks and self._stacks:  # a padded stack holds the same map cells
            pad, padded = next(iter(self._stacks.items()))
            stack = padded[:, pad : pad + self.shape[0], pad : pad + self.shape[1]]
        else:
            stack = self.footprint_lethal_stack(0)
        ix, iy = self.world_to_cell(x, y)
        ok = (ix >= 0) & (iy >= 0) & (ix < self.shape[0]) & (iy < self.shape[1])
        b = self.footprint_bin(yaw)
        b, ix, iy = np.broadcast_arrays(b, np.where(ok, ix, 0), np.where(ok, iy, 0))
        return np.where(ok, stack[b, ix, iy], True)


def oracle_costmap(
    favorable: np.ndarray,
    walls: np.ndarray,
    resolution_m: float,
    unfavorable_tau: float = 0.2,
    config: CostmapConfig | None = None,
    origin_xy=(0.0, 0.0),
) -> Costmap:
    """The oracle's costmap from ground-truth rasters: tau 1 on favourable cells, ``unfavorable_tau``
    elsewhere, walls lethal (the one oracle of ``plan --oracle`` and the ``oracle`` trials)."""
    tau = np.where(favorable, 1.0, float(unfavorable_tau))
    return Costmap.from_tau(tau, origin_xy, resolution_m, config, lethal=walls)
