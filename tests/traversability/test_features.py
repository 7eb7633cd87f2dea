"""TextureBackbone and the backbone protocol: shapes, geometry, determinism, scale, speed."""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest

from traversability.perception.backbones import make_backbone
from traversability.perception.features import (
    Backbone,
    FeatureGrid,
    TextureBackbone,
    TextureBackboneConfig,
)
from traversability.perception.footprints import PatchGrid


def _image(seed: int = 0, size: tuple[int, int] = (288, 288)) -> np.ndarray:
    """Left half smooth bluish noise, right half sandy stripes: two textures in one image."""
    rng = np.random.default_rng(seed)
    h, w = size
    img = np.empty((h, w, 3), np.uint8)
    noise = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 3.0)
    noise = noise / (np.abs(noise).max() + 1e-9)
    blue = np.array([170, 205, 230], np.float32) * (1 + 0.3 * noise[..., None])
    yy, xx = np.mgrid[0:h, 0:w]
    stripes = np.array([214, 180, 110], np.float32) * (1 + 0.3 * np.sin(xx * 0.6 + yy * 0.2))[..., None]
    img[:, : w // 2] = np.clip(blue[:, : w // 2], 0, 255)
    img[:, w // 2 :] = np.clip(stripes[:, w // 2 :], 0, 255)
    return img


def test_grid_shape_dtype_and_protocol():
    b = TextureBackbone()
    assert isinstance(b, Backbone)
    assert (b.descriptor_dim, b.grid, b.input_size) == (384, (36, 36), (288, 288))
    out = b(_image())
    assert isinstance(out, FeatureGrid)
    assert out.features.shape == (36, 36, 384) and out.features.dtype == np.float32
    assert out.patch_grid == PatchGrid(288, 288, 36, 36)
    assert out.flat().shape == (1296, 384)
    assert np.all(np.isfinite(out.features))


def test_deterministic_and_frozen():
    b1, b2 = TextureBackbone(), TextureBackbone()
    img = _image(1)
    a = b1(img).features
    assert np.array_equal(a, b1(img).features)
    assert np.array_equal(a, b2(img.copy()).features)


def test_geometry_is_in_original_pixels():
    b = TextureBackbone()
    out = b(_image(size=(576, 576)))
    assert out.features.shape == (36, 36, 384)
    assert out.patch_grid == PatchGrid(576, 576, 36, 36)
    # resizing a 576 image to 288 first gives (nearly) the same descriptors
    small = cv2.resize(_image(size=(576, 576)), (288, 288), interpolation=cv2.INTER_AREA)
    assert np.allclose(out.features, b(small).features, atol=1e-4)
    wide = b(_image(size=(240, 320)))
    assert wide.patch_grid == PatchGrid(240, 320, 36, 36)


def test_values_roughly_standardised_and_textures_separate():
    f = TextureBackbone()(_image()).features
    flat = f.reshape(-1, f.shape[2])
    assert np.abs(flat).max() < 20.0
    assert np.abs(flat.mean(axis=0)).max() < 5.0
    # patches well inside each half: descriptors differ far more across halves than within
    left, right = f[4:32, 2:14].reshape(-1, 384), f[4:32, 22:34].reshape(-1, 384)
    within = np.linalg.norm(left - left.mean(0), axis=1).mean()
    across = np.linalg.norm(left.mean(0) - right.mean(0))
    assert across > 3.0 * within


def test_neighbourhood_scales_see_context():
    b = TextureBackbone()
    f = b(_image()).features
    d = 96  # per-scale block; scale 1 (patch only) first, then 3, 5, 7 patches
    # next to the border (col 17) the widest scale has moved towards the other side more than
    # the patch-only block, relative to the far interior
    far_l, near, far_r = f[18, 6], f[18, 17], f[18, 30]

    def frac(block):
        s = slice(block * d, (block + 1) * d)
        return np.linalg.norm(near[s] - far_l[s]) / (np.linalg.norm(far_r[s] - far_l[s]) + 1e-9)

    assert frac(3) > frac(0)


def test_clear_errors():
    b = TextureBackbone()
    with pytest.raises(ValueError, match="uint8"):
        b(np.zeros((288, 288, 3), np.float32))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        b(np.zeros((288, 288), np.uint8))
    with pytest.raises(ValueError, match="input_size"):
        TextureBackboneConfig(input_size=(100, 100))
    with pytest.raises(ValueError, match="scales"):
        TextureBackboneConfig(scales=(2,))
    with pytest.raises(ValueError, match="unknown"):
        make_backbone("resnet")
    with pytest.raises(ValueError, match="float32"):
        FeatureGrid(np.zeros((2, 2, 3)), PatchGrid(4, 4, 2, 2))
    with pytest.raises(ValueError, match="patch grid"):
        FeatureGrid(np.zeros((2, 3, 3), np.float32), PatchGrid(4, 4, 2, 2))


def test_factory_and_config_dims():
    b = make_backbone("texture", scales=(1, 3))
    assert b.descriptor_dim == 192 and b(_image()).features.shape == (36, 36, 192)
    b = make_backbone("texture", input_size=(144, 144), grid=(18, 18))
    out = b(_image())
    assert out.features.shape == (18, 18, 384) and out.patch_grid == PatchGrid(288, 288, 18, 18)


def test_fast_on_one_core():
    """The target is <= 15 ms per 288 x 288 frame on one core; assert a loose bound (shared CI)."""
    old = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        b = TextureBackbone()
        img = _image()
        b(img)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            b(img)
            times.append(time.perf_counter() - t0)
    finally:
        cv2.setNumThreads(old)
    assert np.median(times) < 0.1
