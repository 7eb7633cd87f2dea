"""numba kernels of :mod:`traversability.perception.footprints`: patch median depths and quad rasterisation.

* :func:`patch_median_depth_kernel`: the median of the valid depths of every equal-size patch;
* :func:`rasterize_quads_kernel`: the cells whose centre lies inside each convex quadrilateral.

Both perform the numpy reference's floating-point operations in the same order (the median
sorts the valid values and averages the two middle ones, or takes the middle one twice; the
point-in-quad test forms the same edge cross products) and return the same values in the same
order, so every map and association figure is unchanged. ``compiled=False`` on the functions of
:mod:`traversability.perception.footprints` runs the numpy reference, which
``tests/traversability/test_footprint_kernels.py`` compares with these on random and recorded
footprints. Every jitted function the kernels call lives in this file, since numba's cache
checks only the kernel's own file.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def patch_median_depth_kernel(
    depth: np.ndarray, rows: int, cols: int, min_depth_m: float, max_depth_m: float
) -> np.ndarray:
    """(rows, cols) medians of the depths in ``[min_depth_m, max_depth_m]`` (finite) of each
    ``h/rows x w/cols`` patch of ``depth`` (h, w); NaN where a patch has none."""
    h, w = depth.shape
    ph, pw = h // rows, w // cols
    out = np.empty((rows, cols))
    buf = np.empty(ph * pw)
    for i in range(rows):
        for j in range(cols):
            n = 0
            for y in range(i * ph, (i + 1) * ph):
                for x in range(j * pw, (j + 1) * pw):
                    d = np.float64(depth[y, x])
                    if math.isfinite(d) and d >= min_depth_m and d <= max_depth_m:
                        buf[n] = d
                        n += 1
            if n == 0:
                out[i, j] = np.nan
                continue
            s = np.sort(buf[:n])
            hh = n // 2
            lo = hh if n % 2 == 1 else hh - 1
            out[i, j] = (s[lo] + s[hh]) / 2.0
    return out


@njit(cache=True)
def rasterize_quads_kernel(
    q: np.ndarray, ox: float, oy: float, res: float, nx: int, ny: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(quad_index, ix, iy)`` of :func:`traversability.perception.footprints.rasterize_quads` for
    ``q`` (N, 4, 2) float64: per quad with finite corners, in quad order, the grid cells of its
    bounding box row by row (iy outer, ix inner) whose centre passes the edge test; then, in quad
    order, each quad that covers no centre with the cell of its centroid (when on the grid)."""
    n = q.shape[0]
    keep = np.empty(n, np.int64)
    m = 0
    for k in range(n):
        ok = True
        for c in range(4):
            if not (math.isfinite(q[k, c, 0]) and math.isfinite(q[k, c, 1])):
                ok = False
        if ok:
            keep[m] = k
            m += 1
    lo = np.empty((m, 2), np.int64)
    wd = np.empty((m, 2), np.int64)
    total = 0
    for t in range(m):
        k = keep[t]
        for a in range(2):
            vmin, vmax = q[k, 0, a], q[k, 0, a]
            for c in range(1, 4):
                vmin = min(vmin, q[k, c, a])
                vmax = max(vmax, q[k, c, a])
            o = ox if a == 0 else oy
            top = (nx if a == 0 else ny) - 1
            lo_a = max(np.int64(math.floor((vmin - o) / res - 0.5)) + 1, 0)
            hi_a = min(np.int64(math.floor((vmax - o) / res - 0.5)), top)
            lo[t, a] = lo_a
            wd[t, a] = max(hi_a - lo_a + 1, 0)
        total += wd[t, 0] * wd[t, 1]
    out_q = np.empty(total + m, np.int64)
    out_x = np.empty(total + m, np.int64)
    out_y = np.empty(total + m, np.int64)
    covered = np.zeros(m, np.bool_)
    cross = np.empty(4)
    p = 0
    for t in range(m):
        k = keep[t]
        for cy in range(lo[t, 1], lo[t, 1] + wd[t, 1]):
            py = oy + (cy + 0.5) * res
            for cx in range(lo[t, 0], lo[t, 0] + wd[t, 0]):
                px = ox + (cx + 0.5) * res
                for e in range(4):
                    f = (e + 1) % 4
                    cross[e] = (q[k, f, 0] - q[k, e, 0]) * (py - q[k, e, 1]) - (q[k, f, 1] - q[k, e, 1]) * (
                        px - q[k, e, 0]
                    )
                pos, neg = True, True
                for e in range(4):
                    if not cross[e] >= -1e-12:
                        pos = False
                    if not cross[e] <= 1e-12:
                        neg = False
                if pos or neg:
                    out_q[p], out_x[p], out_y[p] = k, cx, cy
                    covered[t] = True
                    p += 1
    for t in range(m):
        if covered[t]:
            continue
        k = keep[t]
        # numpy's mean over the 4 corners: the sum in corner order, then / 4
        sx = ((q[k, 0, 0] + q[k, 1, 0]) + q[k, 2, 0]) + q[k, 3, 0]
        sy = ((q[k, 0, 1] + q[k, 1, 1]) + q[k, 2, 1]) + q[k, 3, 1]
        ix = np.int64(math.floor((sx / 4.0 - ox) / res))
        iy = np.int64(math.floor((sy / 4.0 - oy) / res))
        if 0 <= ix < nx and 0 <= iy < ny:
            out_q[p], out_x[p], out_y[p] = k, ix, iy
            p += 1
    return out_q[:p].copy(), out_x[:p].copy(), out_y[:p].copy()
