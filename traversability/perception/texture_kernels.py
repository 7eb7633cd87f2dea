"""numba kernels of :class:`traversability.perception.features.TextureBackbone`: the per-pixel steps.

The backbone's per-pixel work between OpenCV's filters and OpenCV's area pooling, each in
one pass over the image instead of a chain of numpy temporaries:

* :func:`scale_channels`: the normalised L*a*b* and HSV images;
* :func:`derivative_energies`: the ten oriented first- and second-derivative energy maps of a
  pyramid level from its five Sobel derivatives;
* :func:`lbp_patch_counts`: the rotation-invariant uniform LBP label of every pixel, counted per
  patch;
* :func:`orientation_patch_sums`: the magnitude-weighted, linearly interpolated unsigned
  orientation histogram, summed per patch;
* :func:`soft_bin_maps`: the soft colour-bin memberships;
* :func:`texture_descriptors`: the scaled descriptors from the pooled moments.

Each kernel performs the same floating-point operations, in the same order and precision, as
the numpy expressions it replaces (``TextureBackbone(compiled=False)``, the reference), so the
descriptors are equal bit for bit: float32 arithmetic stays float32, numpy's promotions to
float64 are written out, and the per-patch sums accumulate in the order of ``np.bincount``
(pixels row-major). ``tests/traversability/test_texture_kernels.py`` compares both paths on
random and rendered images. Every jitted function the kernels call lives in this file, since
numba's cache checks only the kernel's own file.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _f32_sqrt(v: np.float32) -> np.float32:
    # the float64 root rounded once to float32 is the correctly rounded float32 root
    return np.float32(np.sqrt(np.float64(v)))


@njit(cache=True)
def scale_channels(a: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """``a * scale`` for an (h, w, C) float32 image and C float32 factors (numpy's broadcast product)."""
    h, w, nc = a.shape
    out = np.empty_like(a)
    for y in range(h):
        for x in range(w):
            for c in range(nc):
                out[y, x, c] = a[y, x, c] * scale[c]
    return out


@njit(cache=True)
def derivative_energies(
    gx: np.ndarray, gy: np.ndarray, gxx: np.ndarray, gyy: np.ndarray, gxy: np.ndarray, out: np.ndarray
) -> None:
    """Fill ``out`` (10, h, w) float32 with |gx|, |gy|, |(gx + gy) r|, |(gy - gx) r| (r = sqrt 1/2),
    |gxx|, |gyy|, |lap/2 + gxy|, |lap/2 - gxy|, sqrt(gx^2 + gy^2) and |lap|, lap = gxx + gyy."""
    h, w = gx.shape
    r = np.float32(math.sqrt(0.5))
    half = np.float32(0.5)
    for y in range(h):
        for x in range(w):
            a, b = gx[y, x], gy[y, x]
            axx, ayy, axy = gxx[y, x], gyy[y, x], gxy[y, x]
            out[0, y, x] = abs(a)
            out[1, y, x] = abs(b)
            out[2, y, x] = abs((a + b) * r)
            out[3, y, x] = abs((b - a) * r)
            lap = axx + ayy
            mid = lap * half
            out[4, y, x] = abs(axx)
            out[5, y, x] = abs(ayy)
            out[6, y, x] = abs(mid + axy)
            out[7, y, x] = abs(mid - axy)
            out[8, y, x] = _f32_sqrt(a * a + b * b)
            out[9, y, x] = abs(lap)


@njit(cache=True)
def _lbp_code_clamped(level: np.ndarray, y: int, x: int, c: np.float32) -> int:
    """The LBP code at a border pixel: neighbours outside the image repeat the edge (as
    ``cv2.BORDER_REPLICATE``)."""
    h, w = level.shape
    dys = (-1, -1, -1, 0, 1, 1, 1, 0)
    dxs = (-1, 0, 1, 1, 1, 0, -1, -1)
    code = 0
    for bit in range(8):
        yy = min(max(y + dys[bit], 0), h - 1)
        xx = min(max(x + dxs[bit], 0), w - 1)
        if level[yy, xx] > c:
            code |= 1 << bit
    return code


@njit(cache=True)
def lbp_patch_counts(level: np.ndarray, threshold: np.float32, rows: int, cols: int, table: np.ndarray) -> np.ndarray:
    """Per patch (row-major), the count of each LBP label (``table[code]``), (rows * cols * nlabels,).

    The code's bit ``k`` is set where the k-th neighbour (clockwise from the top-left, radius 1,
    edge-replicated) exceeds the centre plus ``threshold`` (float32)."""
    h, w = level.shape
    ph, pw = h // rows, w // cols
    nl = 10
    counts = np.zeros(rows * cols * nl, np.int64)
    for y in range(h):
        prow = (y // ph) * cols
        interior = 0 < y < h - 1
        for x in range(w):
            c = level[y, x] + threshold
            if interior and 0 < x < w - 1:
                up, mid, down = level[y - 1], level[y], level[y + 1]
                code = (
                    (up[x - 1] > c)
                    | ((up[x] > c) << 1)
                    | ((up[x + 1] > c) << 2)
                    | ((mid[x + 1] > c) << 3)
                    | ((down[x + 1] > c) << 4)
                    | ((down[x] > c) << 5)
                    | ((down[x - 1] > c) << 6)
                    | ((mid[x - 1] > c) << 7)
                )
            else:
                code = _lbp_code_clamped(level, y, x, c)
            counts[(prow + x // pw) * nl + table[code]] += 1
    return counts


@njit(cache=True)
def soft_bin_maps(lab: np.ndarray, centres: np.ndarray, inv_width: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out`` (12, h, w) float64 with the triangular memberships of L*, a*, b* (``lab`` float32).

    Channel ``ch``'s 4 bins: ``max(1 - |clip(x, c_0, c_3) - c_b| w, 0)`` with the centres
    ``centres[ch]`` and ``w = inv_width[ch]``, in float64 as the reference's numpy promotes them
    (its centres are float64, its inverse widths float32)."""
    h, w = lab.shape[0], lab.shape[1]
    for ch in range(3):
        c0, c3, iw = centres[ch, 0], centres[ch, 3], inv_width[ch]
        for y in range(h):
            for x in range(w):
                v = min(max(np.float64(lab[y, x, ch]), c0), c3)
                for b in range(4):
                    out[4 * ch + b, y, x] = max(1.0 - abs(v - centres[ch, b]) * iw, 0.0)


@njit(cache=True)
def orientation_patch_sums(
    ang: np.ndarray, mag: np.ndarray, scale: np.float32, rows: int, cols: int, nbins: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per patch and bin, the sums of the lower and the upper bin's weights, two (rows * cols * nbins,).

    ``ang`` is ``cv2.phase`` (radians, float32) and ``mag`` the gradient magnitude (float32).
    As the reference: ``a = ang * scale`` (float32), ``lo = int(a)``, the upper weight
    ``(a - lo) * mag`` and the lower ``mag - upper`` in float64, bins ``lo & (nbins - 1)`` and
    ``(lo + 1) & (nbins - 1)`` (``nbins`` a power of two)."""
    h, w = ang.shape
    ph, pw = h // rows, w // cols
    lo_sums = np.zeros(rows * cols * nbins)
    hi_sums = np.zeros(rows * cols * nbins)
    mask = nbins - 1
    for y in range(h):
        for x in range(w):
            a = ang[y, x] * scale
            lo = np.int32(a)
            m = np.float64(mag[y, x])
            w_hi = (np.float64(a) - np.float64(lo)) * m
            base = ((y // ph) * cols + x // pw) * nbins
            lo_sums[base + (lo & mask)] += m - w_hi
            hi_sums[base + ((lo + 1) & mask)] += w_hi
    return lo_sums, hi_sums


@njit(cache=True)
def texture_descriptors(m: np.ndarray, totals: np.ndarray, out: np.ndarray) -> None:
    """Scaled descriptors from pooled moments, written straight into the backbone's output layout.

    ``m`` (S, rows, cols, 96) float32: the pooled moments of every scale; ``totals`` (S, rows,
    cols, 2) float32: each orientation histogram's sum over its bins (numpy's own sum, as the
    reference takes it); ``out`` (rows, cols, S * 96) float32, scale ``s`` in columns
    ``96 s .. 96 s + 95``. Per moment block, the reference's expressions (float32 throughout):
    means ``(x - 0.5) 2``, standard deviations ``sqrt(max(sq - mean^2, 0)) 5`` (NaN kept, as
    ``np.maximum``), derivative energies ``sqrt(x / 8) - 0.5``, orientation bins
    ``x / (total + 1) 4 - 0.5``, LBP fractions ``3 x - 0.3``, colour bins ``2 x - 0.5``."""
    S, R, C, _ = m.shape
    half, two, three, four, five, eight = (
        np.float32(0.5),
        np.float32(2.0),
        np.float32(3.0),
        np.float32(4.0),
        np.float32(5.0),
        np.float32(8.0),
    )
    one, lbp_off, zero = np.float32(1.0), np.float32(0.3), np.float32(0.0)
    for s in range(S):
        o = 96 * s
        for i in range(R):
            for j in range(C):
                src = m[s, i, j]
                dst = out[i, j]
                for k in range(9):
                    mean = src[k]
                    var = src[9 + k] - mean * mean
                    if not (var >= zero or math.isnan(var)):
                        var = zero
                    dst[o + k] = (mean - half) * two
                    dst[o + 9 + k] = _f32_sqrt(var) * five
                for k in range(18, 48):
                    dst[o + k] = _f32_sqrt(src[k] / eight) - half
                p = 48
                for hk in range(2):
                    t = totals[s, i, j, hk] + one
                    for k in range(p, p + 8):
                        dst[o + k] = src[k] / t * four - half
                    for k in range(p + 8, p + 18):
                        dst[o + k] = src[k] * three - lbp_off
                    p += 18
                for k in range(84, 96):
                    dst[o + k] = src[k] * two - half
