"""The observation space of ``Go2Terrain-v0`` (see :class:`envs.gym.go2_env.Go2TerrainEnv`'s table)."""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from envs.go2.camera import CameraConfig

#: proprio: base linear and angular velocity, gravity direction, 12 joint angles and velocities
PROPRIO_DIM = 3 + 3 + 3 + 12 + 12


def observation_space(world_size_m: tuple[float, float], camera: CameraConfig, rgb: bool, depth: bool) -> spaces.Dict:
    """``proprio`` (unbounded but the gravity direction, a unit vector), ``goal`` (dx, dy within
    the world's diagonal, m; dyaw in [-pi, pi]) and, when asked for, the camera's ``rgb`` and
    ``depth`` (clipped to ``camera.far_m``)."""
    lo = np.full(PROPRIO_DIM, -np.inf, np.float32)
    lo[6:9] = -1.0  # gravity direction: a unit vector
    diag = float(math.hypot(*world_size_m))  # robot and goal both lie in the world
    obs: dict[str, spaces.Space] = {
        "proprio": spaces.Box(lo, -lo, (PROPRIO_DIM,), np.float32),
        "goal": spaces.Box(
            np.array([-diag, -diag, -math.pi], np.float32),
            np.array([diag, diag, math.pi], np.float32),
            (3,),
            np.float32,
        ),
    }
    h, w = camera.height_px, camera.width_px
    if rgb:
        obs["rgb"] = spaces.Box(0, 255, (h, w, 3), np.uint8)
    if depth:
        obs["depth"] = spaces.Box(0.0, camera.far_m, (h, w, 1), np.float32)
    return spaces.Dict(obs)
