"""Where an episode of :class:`envs.gym.go2_env.Go2TerrainEnv` starts: the scenario's start pose
with bounded uniform noise, kept 0.5 m inside the world and clear of the walls."""

from __future__ import annotations

import numpy as np

from common.angles import wrap_angle


def sample_start(
    scenario, xy_noise_m: float, yaw_noise_rad: float, rng: np.random.Generator
) -> tuple[float, float, float]:
    """The scenario's start ``(x, y, yaw)`` moved by up to ``xy_noise_m`` and ``yaw_noise_rad``,
    drawn from ``rng`` (the env's ``np_random``); the start itself when both are 0 (nothing drawn).
    A position within 0.5 m of a wall is redrawn, up to 50 times, then the start's is kept."""
    x, y, yaw = scenario.start
    if xy_noise_m == 0.0 and yaw_noise_rad == 0.0:
        return float(x), float(y), float(yaw)
    sx, sy = scenario.size
    margin = 0.5
    for _ in range(50):
        nx, ny = rng.uniform(-xy_noise_m, xy_noise_m, 2)
        cx, cy = float(np.clip(x + nx, margin, sx - margin)), float(np.clip(y + ny, margin, sy - margin))
        if not any(
            w.rect[0] - margin <= cx <= w.rect[2] + margin and w.rect[1] - margin <= cy <= w.rect[3] + margin
            for w in scenario.walls
        ):
            break
    else:
        cx, cy = float(x), float(y)
    dyaw = float(rng.uniform(-yaw_noise_rad, yaw_noise_rad))
    return cx, cy, wrap_angle(float(yaw) + dyaw)
