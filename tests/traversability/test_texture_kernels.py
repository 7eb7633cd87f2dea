"""The texture backbone's numba kernels equal its numpy reference bit for bit."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from traversability.perception.features import _LBP_LABEL, TextureBackbone, TextureBackboneConfig
from traversability.perception.texture_kernels import (
    derivative_energies,
    lbp_patch_counts,
    orientation_patch_sums,
)


def _images() -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    noise = [(rng.random((288, 288, 3)) * 255).astype(np.uint8) for _ in range(2)]
    out = noise + [cv2.GaussianBlur(im, (9, 9), 3) for im in noise]
    ramp = np.tile(np.arange(288, dtype=np.uint8)[:, None, None], (1, 288, 3))
    out += [np.zeros((288, 288, 3), np.uint8), np.full((288, 288, 3), 255, np.uint8), ramp]
    out.append((rng.random((150, 210, 3)) * 255).astype(np.uint8))  # resized to the input size first
    return out


def _assert_same(config: TextureBackboneConfig, images: list[np.ndarray]) -> None:
    ref, fast = TextureBackbone(config, compiled=False), TextureBackbone(config, compiled=True)
    for k, img in enumerate(images):
        a, b = ref(img).features, fast(img).features
        assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
        assert np.array_equal(a, b), f"image {k}: max |diff| {np.abs(a - b).max()}"


def test_default_backbone_is_compiled_and_equal_on_synthetic_images():
    assert TextureBackbone().compiled
    _assert_same(TextureBackboneConfig(), _images())


def test_equal_with_other_grids_and_scales():
    images = _images()[:3]
    _assert_same(TextureBackboneConfig(scales=(1, 3)), images)
    _assert_same(TextureBackboneConfig(input_size=(144, 144), grid=(18, 18)), images)


def test_equal_on_rendered_frames():
    """The body camera's own frames of two scenarios (textured terrain, sky, walls)."""
    from envs.go2.camera import CameraConfig, base_camera_pose, render
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world

    cfg, frames = CameraConfig(), []
    for name in ("paper_sim", "novel_sim"):
        with build_world(load_scenario(name)) as world:
            for k in range(2):
                x, y, yaw = 2.0 + 3 * k, 3.0 + 2 * k, 0.9 * k
                z = float(world.ground_truth.height_at(x, y)) + 0.3
                T = base_camera_pose(np.array([x, y, z]), np.array([0, 0, math.sin(yaw / 2), math.cos(yaw / 2)]), cfg)
                frames.append(render(world.client_id, T, cfg)[0])
    _assert_same(TextureBackboneConfig(), frames)


@pytest.mark.parametrize("seed", [0, 1])
def test_derivative_energies_match_numpy(seed):
    rng = np.random.default_rng(seed)
    gx, gy, gxx, gyy, gxy = (rng.normal(0, 10, (31, 17)).astype(np.float32) for _ in range(5))
    gx[0, :3] = [0.0, -0.0, np.inf]  # signed zeros and an infinity go through abs and sqrt alike
    out = np.empty((10, 31, 17), np.float32)
    derivative_energies(gx, gy, gxx, gyy, gxy, out)
    r = np.float32(np.sqrt(0.5))
    lap = gxx + gyy
    mid = lap * np.float32(0.5)
    want = [np.abs(gx), np.abs(gy), np.abs((gx + gy) * r), np.abs((gy - gx) * r)]
    want += [np.abs(gxx), np.abs(gyy), np.abs(mid + gxy), np.abs(mid - gxy), np.sqrt(gx * gx + gy * gy), np.abs(lap)]
    for k in range(10):
        np.testing.assert_array_equal(out[k], want[k], err_msg=f"map {k}")


def test_lbp_counts_match_numpy_with_ties_and_borders():
    rng = np.random.default_rng(3)
    level = rng.integers(0, 6, (24, 16)).astype(np.float32)  # many ties with the threshold
    threshold = np.float32(1.0)
    counts = lbp_patch_counts(level, threshold, 3, 2, _LBP_LABEL)
    p = np.pad(level, 1, mode="edge")
    code = np.zeros(level.shape, np.int64)
    offsets = ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0), (1, 0))
    for bit, (dy, dx) in enumerate(offsets):
        code |= (p[dy : dy + 24, dx : dx + 16] > level + threshold).astype(np.int64) << bit
    label = _LBP_LABEL[code]
    pid = (np.arange(24)[:, None] // 8) * 2 + np.arange(16)[None, :] // 8
    want = np.bincount((pid * 10 + label).ravel(), minlength=60)
    np.testing.assert_array_equal(counts, want)


def test_orientation_sums_match_bincount():
    rng = np.random.default_rng(5)
    gx, gy = (rng.normal(0, 1, (16, 24)).astype(np.float32) for _ in range(2))
    ang, mag = cv2.phase(gx, gy), np.sqrt(gx * gx + gy * gy)
    scale = np.float32(8 / np.pi)
    lo_sums, hi_sums = orientation_patch_sums(ang, mag, scale, 2, 3, 8)
    a = ang * scale
    lo = a.astype(np.int32)
    w_hi = (a - lo) * mag
    pid = (np.arange(16)[:, None] // 8) * 3 + np.arange(24)[None, :] // 8
    want_lo = np.bincount((pid * 8 + (lo & 7)).ravel(), weights=(mag - w_hi).ravel(), minlength=48)
    want_hi = np.bincount((pid * 8 + ((lo + 1) & 7)).ravel(), weights=w_hi.ravel(), minlength=48)
    np.testing.assert_array_equal(lo_sums, want_lo)
    np.testing.assert_array_equal(hi_sums, want_hi)
