"""Benchmark: one frame of 1296 patch predictions (36 x 36) into the traversability map.

Footprints come from a synthetic depth image of flat ground seen by the design camera
(0.35 m high, 30 degrees down, 80 degree FOV, 576 x 576 px, depth 0.1-8 m) and from a
steeper camera (45 degrees) where all 1296 patches have ground within range, plus a stress
case whose corners each lie on the ground at their own depth (far patches then cover many
cells, unlike footprints at one median depth). Timed on one
core (CPU affinity): ``integrate_frame`` (rasterisation + Eq. paper_spatial_moments + EMA +
fusion), beside two references on the same frame: the bare ``rasterize_quads`` call it
starts with (a floor: the map cannot be faster), and the same per-cell sums done with
``np.add.at`` over the same (patch, cell) pairs instead of one ``np.bincount``.
"""

from __future__ import annotations

import os
import time

import numpy as np

from traversability.mapping.gridmap import N_PROPS, GridMapConfig, TraversabilityGridMap
from traversability.perception.footprints import (
    PatchGrid,
    deproject_patch_corners,
    rasterize_quads,
)

TARGET_MS = 5.0


def _camera(
    pitch_deg: float, height_m: float = 0.35, size_px: int = 576, fov_deg: float = 80.0, true_ground: bool = False
):
    f = 0.5 * size_px / np.tan(np.radians(fov_deg) / 2)
    K = np.array([[f, 0, size_px / 2], [0, f, size_px / 2], [0, 0, 1.0]])
    p = np.radians(pitch_deg)
    z_c = np.array([np.cos(p), 0.0, -np.sin(p)])
    x_c = np.array([0.0, -1.0, 0.0])
    T = np.eye(4)
    T[:3, :3] = np.stack([x_c, np.cross(z_c, x_c), z_c], axis=1)
    T[:3, 3] = [0.3, 0.0, height_m]
    u, v = np.meshgrid(np.arange(size_px) + 0.5, np.arange(size_px) + 0.5)
    rays = np.stack([(u - K[0, 2]) / f, (v - K[1, 2]) / f, np.ones_like(u)], axis=-1)
    dz = rays @ T[2, :3]
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = np.where(dz < 0, -height_m / dz, np.inf)
    grid = PatchGrid(size_px, size_px)
    corners, valid = deproject_patch_corners(depth, K, T, grid)
    if true_ground:  # each corner on the ground at its own depth: larger far footprints
        e = grid.col_edges().astype(float)
        uu, vv = np.meshgrid(e, e)
        r = np.stack([(uu - K[0, 2]) / f, (vv - K[1, 2]) / f, np.ones_like(uu)], axis=-1)
        rz = r @ T[2, :3]
        with np.errstate(divide="ignore", invalid="ignore"):
            zc = np.where(rz < 0, -height_m / rz, np.nan)
        zc[zc > 8.0] = np.nan
        g = (r * zc[..., None]) @ T[:3, :3].T + T[:3, 3]
        n = grid.rows
        corners = np.stack([g[:-1, :-1], g[:-1, 1:], g[1:, 1:], g[1:, :-1]], axis=2).reshape(n * n, 4, 3)
        valid = np.all(np.isfinite(corners), axis=(1, 2))
    return corners[:, :, :2], valid


def _median_ms(fn, frames: int, repeats: int) -> float:
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(frames):
            fn(i)
        per.append((time.perf_counter() - t0) * 1e3 / frames)
    return float(np.median(per))


def _case(corners: np.ndarray, valid: np.ndarray, frames: int, repeats: int) -> dict:
    rng = np.random.default_rng(0)
    n = corners.shape[0]
    mu = rng.uniform(0, 1, (n, N_PROPS))
    var = rng.uniform(0, 0.02, (n, N_PROPS))
    m = TraversabilityGridMap(GridMapConfig(), center_xy=(0.0, 0.0))
    offsets = rng.uniform(-0.05, 0.05, (frames, 1, 1, 2))  # a walking robot's small shifts
    shape, origin, res = m.shape, m.origin_xy, m.resolution_m

    def update(i):
        m.integrate_frame(corners + offsets[i], mu, var, float(i), valid=valid)

    def raster(i):
        rasterize_quads(corners[valid] + offsets[i], origin, res, shape)

    q, ix, iy = rasterize_quads(corners[valid], origin, res, shape)
    vidx = np.flatnonzero(valid)

    def add_at(_i):
        flat = ix * shape[1] + iy
        acc = np.zeros((shape[0] * shape[1], 2 * N_PROPS + 1))
        pm = mu[vidx[q]]
        np.add.at(acc, flat, np.concatenate([pm, var[vidx[q]] + pm * pm, np.ones((q.size, 1))], 1))

    update(0)  # warm-up
    ms = _median_ms(update, frames, repeats)
    ms_raster = _median_ms(raster, frames, repeats)
    ms_add_at = _median_ms(add_at, frames, repeats)
    return {
        "patches": int(n),
        "valid_patches": int(valid.sum()),
        "patch_cell_pairs": int(q.size),
        "cells_per_frame": int(np.unique(ix * shape[1] + iy).size),
        "integrate_frame_ms": round(ms, 3),
        "rasterize_only_ms": round(ms_raster, 3),
        "np_add_at_sums_only_ms": round(ms_add_at, 3),
        "target_ms": TARGET_MS,
        "meets_target": bool(ms <= TARGET_MS),
    }


def bench(args) -> dict:
    """Median ms per 1296-patch frame on one core, for two camera pitches."""
    quick = bool(getattr(args, "quick", False))
    repeats = max(1, int(getattr(args, "repeats", 5)))
    frames = 10 if quick else 40
    cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    if cpus:
        os.sched_setaffinity(0, {min(cpus)})
    try:
        out = {"frames_per_repeat": frames, "repeats": repeats, "one_core": bool(cpus)}
        cases = (
            ("design_camera_pitch30", 30.0, False),
            ("all_valid_pitch45", 45.0, False),
            ("true_ground_footprints_pitch30", 30.0, True),
        )
        for name, pitch, ground in cases:
            out[name] = _case(*_camera(pitch, true_ground=ground), frames, repeats)
    finally:
        if cpus:
            os.sched_setaffinity(0, cpus)
    return out
