"""An RGB-D camera rendered with PyBullet's TinyRenderer (DIRECT mode, no display).

Frames follow OpenCV's camera convention (x right, y down, z along the optical axis);
``T_odom_cam`` (4 x 4) maps points in cam into odom (the simulator's world frame); depth is
metric z-depth in metres, ``inf`` where nothing lies within ``far_m``. The intrinsics ``K``
use continuous pixel coordinates (pixel (u, v) spans [u, u+1) x [v, v+1)), principal point
at the image centre.

**Known offset, kept.** TinyRenderer draws pixel (u, v) from the ray through (u, v + 1) of
``K``, its lower-left corner, not through its centre (u + 0.5, v + 0.5): the returned ``K``
is half a pixel off on both axes (the drawn image's principal point is (W/2 + 0.5, H/2 - 0.5)).
The perception code deprojects with ``K`` as returned, so patch footprints land a little
short of where the pixels looked, by more at longer range. Every committed study is measured
with this ``K``; a corrected one changes every learned figure, so it waits for a round that
reruns them. ``tests/envs/test_camera_geometry.py`` measures the offset against a rendered
ground plane; ``docs/results/camera_k_whatif/`` holds a quick run with the corrected ``K``.

The body-mounted camera of DESIGN.md sits 0.30 m ahead of and 0.05 m above the base origin,
pitched 30 degrees down, with an 80 degree field of view and a 0.1-8 m depth range.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pybullet as p


@dataclass(frozen=True)
class CameraConfig:
    """Intrinsics and mounting of the body camera (defaults from DESIGN.md)."""

    width_px: int = 288
    height_px: int = 288
    fov_deg: float = 80.0  # vertical field of view
    near_m: float = 0.1
    far_m: float = 8.0
    offset_base_m: tuple[float, float, float] = (0.30, 0.0, 0.05)
    pitch_down_deg: float = 30.0
    rate_hz: float = 2.0

    def __post_init__(self) -> None:
        if self.width_px <= 0 or self.height_px <= 0:
            raise ValueError(f"camera size must be positive, got {self.width_px} x {self.height_px}")
        if not 1.0 <= self.fov_deg <= 170.0:
            raise ValueError(f"fov_deg must be in [1, 170], got {self.fov_deg}")
        if not 0 < self.near_m < self.far_m:
            raise ValueError(f"need 0 < near_m < far_m, got {self.near_m}, {self.far_m}")

    def intrinsics(self) -> np.ndarray:
        f = 0.5 * self.height_px / math.tan(math.radians(self.fov_deg) / 2)
        return np.array([[f, 0.0, self.width_px / 2], [0.0, f, self.height_px / 2], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class CameraFrame:
    """One RGB-D image with its stamp, intrinsics and pose."""

    stamp_s: float
    rgb: np.ndarray  # (H, W, 3) uint8
    depth_m: np.ndarray  # (H, W) float32, z-depth, inf where nothing is within range
    K: np.ndarray  # (3, 3)
    T_odom_cam: np.ndarray  # (4, 4)


_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``T_odom_cam`` (OpenCV convention) of a camera at ``eye`` looking at ``target``."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, y, z, eye
    return T


def render(client_id: int, T_odom_cam: np.ndarray, config: CameraConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Render ``(rgb uint8 (H, W, 3), depth_m float32 (H, W), K)`` from a camera pose."""
    T_gl = np.asarray(T_odom_cam, dtype=np.float64) @ _CV_TO_GL
    view = np.linalg.inv(T_gl)
    proj = p.computeProjectionMatrixFOV(config.fov_deg, config.width_px / config.height_px, config.near_m, config.far_m)
    _, _, rgba, zbuf, _ = p.getCameraImage(
        config.width_px,
        config.height_px,
        viewMatrix=view.T.reshape(-1).tolist(),
        projectionMatrix=proj,
        renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
        shadow=0,
        physicsClientId=client_id,
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(config.height_px, config.width_px, 4)[:, :, :3]
    zb = np.asarray(zbuf, dtype=np.float64).reshape(config.height_px, config.width_px)
    n, f = config.near_m, config.far_m
    depth = (f * n / (f - (f - n) * zb)).astype(np.float32)
    depth[zb >= 1.0 - 1e-7] = np.inf
    return np.ascontiguousarray(rgb), depth, config.intrinsics()


def base_camera_pose(base_pos: np.ndarray, base_quat_xyzw: np.ndarray, config: CameraConfig) -> np.ndarray:
    """``T_odom_cam`` of the body camera for a base pose (URDF base origin, quaternion xyzw)."""
    R_ob = np.asarray(p.getMatrixFromQuaternion(list(base_quat_xyzw)), dtype=np.float64).reshape(3, 3)
    a = math.radians(config.pitch_down_deg)
    # Camera axes in the base frame: optical axis forward and tilted down, x to the robot's right.
    z_b = np.array([math.cos(a), 0.0, -math.sin(a)])
    x_b = np.array([0.0, -1.0, 0.0])
    y_b = np.cross(z_b, x_b)
    T = np.eye(4)
    T[:3, :3] = R_ob @ np.stack([x_b, y_b, z_b], axis=1)
    T[:3, 3] = np.asarray(base_pos, dtype=np.float64) + R_ob @ np.asarray(config.offset_base_m)
    return T


class BodyCamera:
    """The Go2's head camera: call :meth:`capture` with the base pose to get a frame."""

    def __init__(self, client_id: int, config: CameraConfig = CameraConfig()) -> None:
        self.client_id = int(client_id)
        self.config = config
        #: wall time spent rendering since construction (s), for the benchmarks' shares
        self.render_s = 0.0

    def capture(self, stamp_s: float, base_pos: np.ndarray, base_quat_xyzw: np.ndarray) -> CameraFrame:
        t0 = time.perf_counter()
        T = base_camera_pose(base_pos, base_quat_xyzw, self.config)
        rgb, depth, K = render(self.client_id, T, self.config)
        self.render_s += time.perf_counter() - t0
        return CameraFrame(stamp_s=float(stamp_s), rgb=rgb, depth_m=depth, K=K, T_odom_cam=T)
