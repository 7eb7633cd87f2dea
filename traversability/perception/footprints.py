"""Patch footprints: where each image patch lies on the ground, and which grid cells it covers.

Paper, Sec. III-B: "We approximate its ground footprint by deprojecting the four patch
corners at the median depth of the corresponding image region." The same footprints feed
the 5 cm contact-association grid and the 0.1 m traversability map (Sec. III-E).

Conventions: the camera frame is OpenCV's (x right, y down, z along the optical axis);
depth is metric z-depth (metres along the optical axis); ``T_odom_cam`` (4 x 4) maps
points in cam into odom; a grid is described by its ``origin_xy`` (odom coordinates of the
lower corner of cell (0, 0)), its ``resolution_m`` and ``shape`` (nx, ny); cell (ix, iy)
spans ``origin + [ix, ix+1) * res`` along x and likewise along y.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PatchGrid:
    """How an image of ``height_px`` x ``width_px`` divides into ``rows`` x ``cols`` patches."""

    height_px: int
    width_px: int
    rows: int = 36
    cols: int = 36

    def __post_init__(self) -> None:
        for name in ("height_px", "width_px", "rows", "cols"):
            if getattr(self, name) <= 0:
                raise ValueError(f"PatchGrid.{name} must be positive, got {getattr(self, name)}")
        if self.rows > self.height_px or self.cols > self.width_px:
            raise ValueError(
                f"PatchGrid of {self.rows} x {self.cols} patches does not fit an image of "
                f"{self.height_px} x {self.width_px} px"
            )

    def row_edges(self) -> np.ndarray:
        """Pixel row boundaries, ``rows + 1`` integers from 0 to ``height_px``."""
        return np.round(np.linspace(0, self.height_px, self.rows + 1)).astype(int)

    def col_edges(self) -> np.ndarray:
        """Pixel column boundaries, ``cols + 1`` integers from 0 to ``width_px``."""
        return np.round(np.linspace(0, self.width_px, self.cols + 1)).astype(int)


def nanmedian_last_axis(x: np.ndarray) -> np.ndarray:
    """``np.nanmedian(x, axis=-1)`` (NaN where a row has no finite value), without its warnings.

    The same values as numpy's: for rows shorter than 600 numpy takes a masked median, which
    sorts, picks the low and high middle values of the valid ones (the same one twice for an
    odd count) and returns ``(low + high) / 2``; here a plain sort (NaN last) and the same
    picks and arithmetic, without the masked-array machinery (several times faster)."""
    x = np.asarray(x, dtype=np.float64)
    s = np.sort(x, axis=-1)  # NaN sorts last: the valid values lead, in ascending order
    n = np.count_nonzero(~np.isnan(x), axis=-1)
    h = n // 2
    lo = np.where(n % 2 == 1, h, h - 1)
    low = np.take_along_axis(s, lo[..., None], axis=-1)[..., 0]
    high = np.take_along_axis(s, h[..., None], axis=-1)[..., 0]
    out = (low + high) / 2.0
    out[n == 0] = np.nan
    return out


def patch_median_depth(
    depth_m: np.ndarray,
    grid: PatchGrid,
    min_depth_m: float = 0.1,
    max_depth_m: float = 8.0,
    compiled: bool = True,
) -> np.ndarray:
    """Median of the valid depths inside each patch, (rows, cols); NaN where none is valid.

    ``compiled``: equal-size patches (the usual case) go through
    :func:`traversability.perception.footprint_kernels.patch_median_depth_kernel` (the same
    values); False runs numpy, the reference."""
    depth = np.asarray(depth_m)
    if depth.shape != (grid.height_px, grid.width_px):
        raise ValueError(f"depth image is {depth.shape}, the patch grid expects {(grid.height_px, grid.width_px)}")
    equal = grid.height_px % grid.rows == 0 and grid.width_px % grid.cols == 0
    if compiled and equal and depth.dtype in (np.float32, np.float64):
        from traversability.perception.footprint_kernels import patch_median_depth_kernel

        return patch_median_depth_kernel(
            np.ascontiguousarray(depth), grid.rows, grid.cols, float(min_depth_m), float(max_depth_m)
        )
    depth = depth.astype(np.float64, copy=False)
    valid = np.isfinite(depth) & (depth >= min_depth_m) & (depth <= max_depth_m)
    d = np.where(valid, depth, np.nan)
    re, ce = grid.row_edges(), grid.col_edges()
    out = np.full((grid.rows, grid.cols), np.nan)
    # Equal-size patches (the usual case) vectorise into one reshape.
    if equal:
        ph, pw = grid.height_px // grid.rows, grid.width_px // grid.cols
        blocks = d.reshape(grid.rows, ph, grid.cols, pw).transpose(0, 2, 1, 3).reshape(grid.rows, grid.cols, -1)
        return nanmedian_last_axis(blocks)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for i in range(grid.rows):
            for j in range(grid.cols):
                out[i, j] = np.nanmedian(d[re[i] : re[i + 1], ce[j] : ce[j + 1]])
    return out


def deproject_patch_corners(
    depth_m: np.ndarray,
    K: np.ndarray,
    T_odom_cam: np.ndarray,
    grid: PatchGrid,
    min_depth_m: float = 0.1,
    max_depth_m: float = 8.0,
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Footprint corners of every patch in odom (``compiled``: :func:`patch_median_depth`'s).

    Returns ``corners`` (rows*cols, 4, 3) in odom (corner order: top-left, top-right,
    bottom-right, bottom-left in the image) and ``valid`` (rows*cols,) bool, False where a
    patch has no valid depth. Patches are numbered row-major (``i * cols + j``).
    """
    K = np.asarray(K, dtype=np.float64)
    T = np.asarray(T_odom_cam, dtype=np.float64)
    if K.shape != (3, 3) or T.shape != (4, 4):
        raise ValueError(f"K must be 3 x 3 and T_odom_cam 4 x 4, got {K.shape} and {T.shape}")
    z = patch_median_depth(depth_m, grid, min_depth_m, max_depth_m, compiled).reshape(-1)
    re, ce = grid.row_edges().astype(np.float64), grid.col_edges().astype(np.float64)
    jj, ii = np.meshgrid(np.arange(grid.cols), np.arange(grid.rows))
    ii, jj = ii.reshape(-1), jj.reshape(-1)
    u = np.stack([ce[jj], ce[jj + 1], ce[jj + 1], ce[jj]], axis=1)  # (P, 4) pixel x
    v = np.stack([re[ii], re[ii], re[ii + 1], re[ii + 1]], axis=1)  # (P, 4) pixel y
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    zz = np.repeat(z[:, None], 4, axis=1)
    pc = np.stack([(u - cx) / fx * zz, (v - cy) / fy * zz, zz], axis=-1)  # (P, 4, 3) cam
    corners = pc @ T[:3, :3].T + T[:3, 3]
    valid = np.isfinite(z)
    return corners, valid


def rasterize_quads(
    corners_xy: np.ndarray,
    origin_xy: np.ndarray,
    resolution_m: float,
    shape: tuple[int, int],
    compiled: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cells whose centre lies inside each convex quadrilateral.

    ``corners_xy`` is (N, 4, 2) in odom, corners in order around the quad (either sense).
    Returns ``(quad_index, ix, iy)``, three int arrays of equal length, one entry per
    covered (quad, cell) pair; cells outside the grid are dropped. A quad smaller than a
    cell still covers the cell that holds its centroid, so no patch is lost. ``compiled`` runs
    :func:`traversability.perception.footprint_kernels.rasterize_quads_kernel` (the same
    entries in the same order); False runs numpy, the reference.
    """
    q = np.asarray(corners_xy, dtype=np.float64)
    if q.ndim != 3 or q.shape[1:] != (4, 2):
        raise ValueError(f"corners_xy must be (N, 4, 2), got {q.shape}")
    nx, ny = int(shape[0]), int(shape[1])
    ox, oy = float(origin_xy[0]), float(origin_xy[1])
    res = float(resolution_m)
    if res <= 0:
        raise ValueError(f"resolution_m must be positive, got {resolution_m}")
    if compiled:
        from traversability.perception.footprint_kernels import rasterize_quads_kernel

        return rasterize_quads_kernel(np.ascontiguousarray(q), ox, oy, res, nx, ny)
    finite = np.all(np.isfinite(q), axis=(1, 2))
    idx_all = np.nonzero(finite)[0]
    if idx_all.size == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e.copy(), e.copy()
    q = q[idx_all]
    # Cell-index bounding boxes (on centres: centre of cell i is origin + (i + 0.5) res).
    lo = np.floor((q.min(axis=1) - [ox, oy]) / res - 0.5).astype(np.int64) + 1
    hi = np.floor((q.max(axis=1) - [ox, oy]) / res - 0.5).astype(np.int64)
    lo = np.maximum(lo, 0)
    hi[:, 0] = np.minimum(hi[:, 0], nx - 1)
    hi[:, 1] = np.minimum(hi[:, 1], ny - 1)
    w = np.maximum(hi - lo + 1, 0)
    counts = w[:, 0] * w[:, 1]
    total = int(counts.sum())
    out_q, out_x, out_y = [], [], []
    if total > 0:
        rep = np.repeat(np.arange(len(q)), counts)
        start = np.repeat(np.cumsum(counts) - counts, counts)
        k = np.arange(total) - start
        wx = w[rep, 0]
        cx = lo[rep, 0] + k % np.maximum(wx, 1)
        cy = lo[rep, 1] + k // np.maximum(wx, 1)
        px = ox + (cx + 0.5) * res
        py = oy + (cy + 0.5) * res
        qq = q[rep]
        # Inside a convex polygon: all edge cross products share a sign (zero allowed).
        cross = np.empty((total, 4))
        for e in range(4):
            a, b = qq[:, e], qq[:, (e + 1) % 4]
            cross[:, e] = (b[:, 0] - a[:, 0]) * (py - a[:, 1]) - (b[:, 1] - a[:, 1]) * (px - a[:, 0])
        inside = np.all(cross >= -1e-12, axis=1) | np.all(cross <= 1e-12, axis=1)
        out_q.append(rep[inside])
        out_x.append(cx[inside])
        out_y.append(cy[inside])
    # Quads that cover no cell centre keep the cell of their centroid.
    covered = np.zeros(len(q), dtype=bool)
    if out_q:
        covered[out_q[0]] = True
    small = np.nonzero(~covered)[0]
    if small.size:
        c = q[small].mean(axis=1)
        ix = np.floor((c[:, 0] - ox) / res).astype(np.int64)
        iy = np.floor((c[:, 1] - oy) / res).astype(np.int64)
        ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
        out_q.append(small[ok])
        out_x.append(ix[ok])
        out_y.append(iy[ok])
    qi = np.concatenate(out_q) if out_q else np.zeros(0, dtype=np.int64)
    xi = np.concatenate(out_x) if out_x else np.zeros(0, dtype=np.int64)
    yi = np.concatenate(out_y) if out_y else np.zeros(0, dtype=np.int64)
    return idx_all[qi].astype(np.int64), xi.astype(np.int64), yi.astype(np.int64)
