"""Ground truth of a scenario, for evaluation only: which surface, friction and height where.

The world is discretised once on a square grid of ``cell_m`` (0.1 m by default). A cell's
surface is the one painted at its centre (later patches cover earlier ones); heights live
on the cell corners, and each cell is split into two triangles along its (i, j)-(i+1, j+1)
diagonal. The PyBullet terrain (:mod:`envs.world.terrain`) is built from exactly these cells and
triangles, so ``surface_at`` and ``height_at`` agree with what the simulator's bodies are,
not only with the scenario's idealised shapes.

Nothing here imports pybullet: the planner's oracle, the metrics and the map benchmark use
it on plain arrays. Grids are indexed ``[ix, iy]`` with shape ``(nx, ny)``; cell (ix, iy)
spans ``[ix, ix + 1) * res`` along x and likewise along y from the world origin (0, 0).
"""

from __future__ import annotations

import math

import numpy as np

from envs.world.scenario import Elevation, Scenario


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def points_in_polygon(x: np.ndarray, y: np.ndarray, poly: tuple[tuple[float, float], ...]) -> np.ndarray:
    """Even-odd rule, vectorised over points; points on an edge may fall either way."""
    inside = np.zeros(np.shape(x), dtype=bool)
    n = len(poly)
    for k in range(n):
        x0, y0 = poly[k]
        x1, y1 = poly[(k + 1) % n]
        if y0 == y1:
            continue
        crosses = (y0 > y) != (y1 > y)
        xint = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xint)
    return inside


def elevation_height(features: tuple[Elevation, ...], x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Analytic terrain height (m) of a scenario's elevation features at points (x, y)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    h = np.zeros(np.broadcast(x, y).shape)
    for f in features:
        if f.kind == "ramp":
            x0, y0, x1, y1 = f.rect  # type: ignore[misc]
            along, across = (x, y) if f.axis == "x" else (y, x)
            a0, a1 = (x0, x1) if f.axis == "x" else (y0, y1)
            c0, c1 = (y0, y1) if f.axis == "x" else (x0, x1)
            s = _smoothstep((along - a0) / (a1 - a0))
            dist = np.maximum(np.maximum(c0 - across, across - c1), 0.0)
            w = (dist <= 0).astype(float) if f.blend_m <= 0 else _smoothstep(1.0 - dist / f.blend_m)
            h = h + f.rise * s * w
        elif f.kind == "bump":
            cx, cy = f.center  # type: ignore[misc]
            r = np.hypot(x - cx, y - cy)
            h = h + np.where(r < f.radius, f.height * 0.5 * (1.0 + np.cos(np.pi * r / f.radius)), 0.0)
    return h


class GroundTruth:
    """Surface labels, friction, favourability and height of a scenario on its terrain grid."""

    def __init__(self, scenario: Scenario, cell_m: float = 0.1) -> None:
        if cell_m <= 0:
            raise ValueError(f"cell_m must be positive, got {cell_m}")
        self.scenario = scenario
        self.cell_m = float(cell_m)
        sx, sy = scenario.size
        self.nx = max(1, int(round(sx / cell_m)))
        self.ny = max(1, int(round(sy / cell_m)))
        self.surface_names: tuple[str, ...] = scenario.surface_names
        surf = [scenario.surfaces[n] for n in self.surface_names]
        self.friction_by_label = np.array([s.friction for s in surf])
        self.favorable_by_label = np.array([s.favorable for s in surf], dtype=bool)
        cx = (np.arange(self.nx) + 0.5) * self.cell_x
        cy = (np.arange(self.ny) + 0.5) * self.cell_y
        X, Y = np.meshgrid(cx, cy, indexing="ij")
        self.labels = self._paint(X, Y)
        vx = np.arange(self.nx + 1) * self.cell_x
        vy = np.arange(self.ny + 1) * self.cell_y
        VX, VY = np.meshgrid(vx, vy, indexing="ij")
        self.vertex_heights = elevation_height(scenario.elevation, VX, VY)

    # The grid divides the world exactly; cells may be slightly non-square when a size is
    # not a multiple of cell_m.
    @property
    def cell_x(self) -> float:
        return self.scenario.size[0] / self.nx

    @property
    def cell_y(self) -> float:
        return self.scenario.size[1] / self.ny

    def _paint(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        idx = {n: i for i, n in enumerate(self.surface_names)}
        labels = np.full(x.shape, idx[self.scenario.default_surface], dtype=np.int16)
        for p in self.scenario.patches:
            if p.rect is not None:
                x0, y0, x1, y1 = p.rect
                mask = (x >= x0) & (x < x1) & (y >= y0) & (y < y1)
            else:
                mask = points_in_polygon(x, y, p.vertices())
            labels[mask] = idx[p.surface]
        return labels

    # ------------------------------------------------------------------ point queries
    def _cell(self, x, y) -> tuple[np.ndarray, np.ndarray]:
        if type(x) is float and type(y) is float and math.isfinite(x) and math.isfinite(y):
            # one point (the drive loop's per-tick ground-truth lookups): the same floor and
            # clip on plain numbers, without numpy's per-call cost
            return min(max(math.floor(x / self.cell_x), 0), self.nx - 1), min(
                max(math.floor(y / self.cell_y), 0), self.ny - 1
            )
        ix = np.clip(np.floor(np.asarray(x, dtype=np.float64) / self.cell_x).astype(np.int64), 0, self.nx - 1)
        iy = np.clip(np.floor(np.asarray(y, dtype=np.float64) / self.cell_y).astype(np.int64), 0, self.ny - 1)
        return ix, iy

    def surface_index_at(self, x, y) -> np.ndarray:
        """Label (index into :attr:`surface_names`) at points; outside the world: nearest cell."""
        ix, iy = self._cell(x, y)
        return self.labels[ix, iy]

    def surface_at(self, x, y):
        """Surface name at a point (str), or an object array of names for arrays of points."""
        lab = self.surface_index_at(x, y)
        if np.ndim(lab) == 0:
            return self.surface_names[int(lab)]
        return np.array(self.surface_names, dtype=object)[lab]

    def friction_at(self, x, y):
        v = self.friction_by_label[self.surface_index_at(x, y)]
        return float(v) if np.ndim(v) == 0 else v

    def favorable_at(self, x, y):
        v = self.favorable_by_label[self.surface_index_at(x, y)]
        return bool(v) if np.ndim(v) == 0 else v

    def height_at(self, x, y):
        """Terrain height (m), interpolated on the same triangles as the collision mesh."""
        if isinstance(x, float) and isinstance(y, float) and math.isfinite(x) and math.isfinite(y):
            return self._height_at_point(x, y)
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        ix, iy = self._cell(x, y)
        u = np.clip(x / self.cell_x - ix, 0.0, 1.0)
        v = np.clip(y / self.cell_y - iy, 0.0, 1.0)
        H = self.vertex_heights
        h00, h10, h01, h11 = H[ix, iy], H[ix + 1, iy], H[ix, iy + 1], H[ix + 1, iy + 1]
        # Triangles (00, 10, 11) below the diagonal (u >= v) and (00, 11, 01) above it.
        lower = h00 + u * (h10 - h00) + v * (h11 - h10)
        upper = h00 + u * (h11 - h01) + v * (h01 - h00)
        out = np.where(u >= v, lower, upper)
        return float(out) if out.ndim == 0 else out

    def _height_at_point(self, x: float, y: float) -> float:
        """:meth:`height_at` for one point in plain floats (the same operations, no arrays): the
        fall check asks it at 50 Hz, where numpy's per-call overhead was most of its cost."""
        cx, cy = self.cell_x, self.cell_y
        ix = min(max(math.floor(x / cx), 0), self.nx - 1)
        iy = min(max(math.floor(y / cy), 0), self.ny - 1)
        u = min(max(x / cx - ix, 0.0), 1.0)
        v = min(max(y / cy - iy, 0.0), 1.0)
        H = self.vertex_heights
        h00, h10, h01, h11 = float(H[ix, iy]), float(H[ix + 1, iy]), float(H[ix, iy + 1]), float(H[ix + 1, iy + 1])
        if u >= v:
            return h00 + u * (h10 - h00) + v * (h11 - h10)
        return h00 + u * (h11 - h01) + v * (h01 - h00)

    # ------------------------------------------------------------------ rasters
    def _centres(self, resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
        if resolution_m <= 0:
            raise ValueError(f"resolution_m must be positive, got {resolution_m}")
        # whole cells that cover the world, as the global map counts them (a last partial cell
        # is sampled at its centre, which may lie outside: the nearest world cell answers)
        nx, ny = (max(1, math.ceil(v / resolution_m - 1e-9)) for v in self.scenario.size)
        cx = (np.arange(nx) + 0.5) * resolution_m
        cy = (np.arange(ny) + 0.5) * resolution_m
        return np.meshgrid(cx, cy, indexing="ij")

    def label_raster(self, resolution_m: float) -> np.ndarray:
        """Top-down surface labels (nx, ny) at any resolution, sampled at cell centres."""
        X, Y = self._centres(resolution_m)
        return self.surface_index_at(X, Y)

    def favorable_raster(self, resolution_m: float) -> np.ndarray:
        """Top-down favourability (bool, (nx, ny)) at any resolution."""
        return self.favorable_by_label[self.label_raster(resolution_m)]

    def height_raster(self, resolution_m: float) -> np.ndarray:
        X, Y = self._centres(resolution_m)
        return self.height_at(X, Y)

    def wall_raster(self, resolution_m: float) -> np.ndarray:
        """True where a wall stands (bool, (nx, ny))."""
        X, Y = self._centres(resolution_m)
        mask = np.zeros(X.shape, dtype=bool)
        for w in self.scenario.walls:
            x0, y0, x1, y1 = w.rect
            mask |= (X >= x0) & (X <= x1) & (Y >= y0) & (Y <= y1)
        return mask

    def area_m2(self) -> dict[str, float]:
        """Painted area of each surface on the terrain grid."""
        counts = np.bincount(self.labels.reshape(-1), minlength=len(self.surface_names))
        return {n: float(c * self.cell_x * self.cell_y) for n, c in zip(self.surface_names, counts)}
