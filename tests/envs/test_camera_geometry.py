"""The body camera's geometry against what TinyRenderer draws (envs/go2/camera.py).

Depth is metric z-depth and the intrinsics' focal length and axes are TinyRenderer's; the
principal point is not: TinyRenderer draws pixel (c, r) from the ray through (c, r + 1) in K's
continuous coordinates, not (c + 0.5, r + 0.5). The returned K is kept (every committed study
is measured with it); this test measures the offset, so that a change of K or of the
projection shows here.
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from envs.go2.camera import CameraConfig, look_at, render


@pytest.fixture(scope="module")
def ground_frame():
    cid = p.connect(p.DIRECT)
    try:
        shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[30, 30, 0.05], physicsClientId=cid)
        p.createMultiBody(0, -1, shape, basePosition=[0, 0, -0.05], physicsClientId=cid)
        T = look_at(np.array([0.0, 0.0, 1.0]), np.array([2.0, 0.7, 0.0]))
        roll = 0.35
        T[:3, :3] = T[:3, :3] @ np.array([[np.cos(roll), -np.sin(roll), 0], [np.sin(roll), np.cos(roll), 0], [0, 0, 1]])
        _, depth, K = render(cid, T, CameraConfig(width_px=320, height_px=240))
    finally:
        p.disconnect(cid)
    return depth, K, T


def _ground_depth_error(depth, K, T, du: float, dv: float) -> float:
    """Largest |rendered depth - z-depth of the ground z = 0| along the ray of K through (c + du, r + dv)."""
    H, W = depth.shape
    uu, vv = np.meshgrid(np.arange(W) + du, np.arange(H) + dv)
    ray = np.stack([(uu - K[0, 2]) / K[0, 0], (vv - K[1, 2]) / K[1, 1], np.ones_like(uu)], -1) @ T[:3, :3].T
    z = -T[2, 3] / ray[..., 2]
    m = np.isfinite(depth) & (z > 0.1) & (z < 7.5)
    return float(np.abs(depth[m] - z[m]).max())


def test_rendered_pixels_sample_k_at_their_lower_left_corner(ground_frame):
    depth, K, T = ground_frame
    assert K[0, 2] == 160 and K[1, 2] == 120  # the image centre, as the docstring says
    at_corner = _ground_depth_error(depth, K, T, 0.0, 1.0)
    at_centre = _ground_depth_error(depth, K, T, 0.5, 0.5)
    assert at_corner < 1e-3  # TinyRenderer's rays: depth agrees to rounding
    assert at_centre > 20 * at_corner  # the pixel centres of K's convention: half a pixel off on both axes
