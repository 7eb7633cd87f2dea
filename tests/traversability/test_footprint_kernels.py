"""The footprint kernels equal the numpy reference: the same medians, the same (quad, cell) entries in the same order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from traversability.perception.footprints import (
    PatchGrid,
    deproject_patch_corners,
    patch_median_depth,
    rasterize_quads,
)


def _depth(rng, shape, dtype, patch=(8, 8)) -> np.ndarray:
    d = rng.uniform(0.0, 9.0, shape)
    d[rng.uniform(size=shape) < 0.1] = np.nan
    d[rng.uniform(size=shape) < 0.05] = np.inf
    ph, pw = patch
    d[:ph, :pw] = np.inf  # a whole patch without a valid depth
    d[ph : 2 * ph, :pw] = 4.0  # ties: every value of a patch equal
    return d.astype(dtype)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("grid", [PatchGrid(288, 288, 36, 36), PatchGrid(96, 64, 12, 4), PatchGrid(90, 90, 9, 9)])
def test_patch_median_depth_equals_numpy(dtype, grid):
    rng = np.random.default_rng(3)
    d = _depth(rng, (grid.height_px, grid.width_px), dtype, (grid.height_px // grid.rows, grid.width_px // grid.cols))
    fast = patch_median_depth(d, grid, 0.1, 8.0)
    ref = patch_median_depth(d, grid, 0.1, 8.0, compiled=False)
    assert fast.dtype == ref.dtype == np.float64
    assert np.array_equal(fast, ref, equal_nan=True)
    assert np.isnan(fast).any() and np.isfinite(fast).any()


def test_unequal_patches_still_take_the_reference():
    d = _depth(np.random.default_rng(4), (50, 70), np.float64)
    grid = PatchGrid(50, 70, 6, 9)  # 50 / 6 and 70 / 9 are not whole
    assert np.array_equal(patch_median_depth(d, grid), patch_median_depth(d, grid, compiled=False), equal_nan=True)


def _quads(rng, n: int) -> np.ndarray:
    """Convex quads: rotated rectangles and trapezoids from 1 cm to 2 m, either winding, some off the grid."""
    centre = rng.uniform(-1.0, 7.0, (n, 2))
    half = np.exp(rng.uniform(np.log(0.005), np.log(1.0), (n, 2)))
    shrink = rng.uniform(0.3, 1.0, n)  # the far edge of a trapezoid, as a deprojected patch's
    local = np.stack(
        [
            np.stack([-half[:, 0], -half[:, 1]], -1),
            np.stack([half[:, 0], -half[:, 1]], -1),
            np.stack([half[:, 0] * shrink, half[:, 1]], -1),
            np.stack([-half[:, 0] * shrink, half[:, 1]], -1),
        ],
        axis=1,
    )
    a = rng.uniform(-math.pi, math.pi, n)
    R = np.stack([np.stack([np.cos(a), -np.sin(a)], -1), np.stack([np.sin(a), np.cos(a)], -1)], axis=1)
    q = np.einsum("nij,nkj->nki", R, local) + centre[:, None, :]
    flip = rng.uniform(size=n) < 0.5
    q[flip] = q[flip, ::-1]
    q[rng.uniform(size=n) < 0.05, 2, 1] = np.nan
    return q


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rasterize_quads_equals_numpy_entry_by_entry(seed):
    rng = np.random.default_rng(seed)
    q = _quads(rng, 400)
    origin, res, shape = np.array([0.0, 0.5]), 0.1, (60, 45)
    fast = rasterize_quads(q, origin, res, shape)
    ref = rasterize_quads(q, origin, res, shape, compiled=False)
    for a, b in zip(fast, ref):
        assert a.dtype == b.dtype == np.int64
        np.testing.assert_array_equal(a, b)
    covered = set(ref[0].tolist())
    finite = np.nonzero(np.isfinite(q).all(axis=(1, 2)))[0]
    assert len(covered) > 100 and not covered - set(finite.tolist())  # centroid cells of tiny quads too


def test_rasterize_quads_empty_and_all_off_grid():
    origin, res, shape = np.zeros(2), 0.1, (10, 10)
    for q in (np.zeros((0, 4, 2)), np.full((3, 4, 2), np.nan), _quads(np.random.default_rng(5), 20) + 100.0):
        for a, b in zip(rasterize_quads(q, origin, res, shape), rasterize_quads(q, origin, res, shape, compiled=False)):
            np.testing.assert_array_equal(a, b)


def test_deprojected_frame_footprints_equal():
    """A rendered paper_sim frame's patch corners, and the map cells they cover."""
    from envs.go2.camera import CameraConfig, base_camera_pose, render
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world

    cfg = CameraConfig()
    with build_world(load_scenario("paper_sim")) as world:
        x, y, yaw = 4.5, 9.0, 0.3  # across the ice border
        z = float(world.ground_truth.height_at(x, y)) + 0.30
        T = base_camera_pose(np.array([x, y, z]), np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]), cfg)
        _, depth, K = render(world.client_id, T, cfg)
    grid = PatchGrid(cfg.height_px, cfg.width_px, 36, 36)
    corners, valid = deproject_patch_corners(depth, K, T, grid)
    ref_corners, ref_valid = deproject_patch_corners(depth, K, T, grid, compiled=False)
    assert np.array_equal(valid, ref_valid) and np.array_equal(corners, ref_corners, equal_nan=True)
    xy = corners[valid][:, :, :2]
    origin = xy.reshape(-1, 2).min(axis=0) - 0.3
    for a, b in zip(
        rasterize_quads(xy, origin, 0.1, (120, 120)), rasterize_quads(xy, origin, 0.1, (120, 120), compiled=False)
    ):
        np.testing.assert_array_equal(a, b)
