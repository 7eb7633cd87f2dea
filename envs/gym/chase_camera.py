"""The third-person chase view of the Go2: its camera and its render (the env's
``render_mode="rgb_array"`` and the trial videos)."""

from __future__ import annotations

import math

import numpy as np

from envs.go2.camera import CameraConfig, look_at, render


def chase_camera(width_px: int = 320, height_px: int = 240) -> CameraConfig:
    """The third-person chase view's camera (``render`` and the trial videos)."""
    return CameraConfig(width_px=int(width_px), height_px=int(height_px), fov_deg=60.0, near_m=0.05, far_m=30.0)


def chase_view(client_id: int, base_pos: np.ndarray, yaw: float, camera: CameraConfig) -> np.ndarray:
    """Render the chase view 2.2 m behind and 1.3 m above the base, looking at it (uint8 RGB)."""
    x, y, z = (float(v) for v in base_pos[:3])
    eye = np.array([x - 2.2 * math.cos(yaw), y - 2.2 * math.sin(yaw), z + 1.3])
    rgb, _, _ = render(client_id, look_at(eye, np.array([x, y, z])), camera)
    return rgb


def step_rate_fps(dt_s: float) -> float:
    """``metadata["render_fps"]`` of an env stepping every ``dt_s``: 1 / dt, an int where it is one."""
    fps = 1.0 / dt_s
    return int(round(fps)) if abs(fps - round(fps)) < 1e-6 else fps
