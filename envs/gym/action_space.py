"""The action space of ``Go2Terrain-v0`` (see :class:`envs.gym.go2_env.Go2TerrainEnv`'s table):
a ``Box(-1, 1, (3,))`` scaled by ``command_limits`` to the gait controller's velocity command."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from envs.go2.controller_config import ControllerConfig


def action_space() -> spaces.Box:
    return spaces.Box(-1.0, 1.0, (3,), np.float32)


def checked_command_limits(command_limits) -> np.ndarray:
    """``command_limits`` as (3,) float64: positive, finite and within the controller's own limits
    (``ControllerConfig.max_cmd``, where a larger command is clipped); else a ValueError."""
    limits = np.asarray(command_limits, dtype=np.float64)
    if limits.shape != (3,) or not np.all(np.isfinite(limits)) or np.any(limits <= 0):
        raise ValueError(f"command_limits must be 3 positive numbers, got {command_limits}")
    ceiling = np.asarray(ControllerConfig().max_cmd)
    if np.any(limits > ceiling):
        raise ValueError(
            f"command_limits {list(map(float, limits))} exceed the gait controller's command limits "
            f"{list(map(float, ceiling))} (ControllerConfig.max_cmd), where a larger command is clipped"
        )
    return limits


def command_of(action, limits: np.ndarray) -> np.ndarray:
    """The velocity command (vx, vy, wz) of an action: clipped to [-1, 1], scaled by ``limits``."""
    a = np.asarray(action, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"action must be 3 finite numbers, got {action!r}")
    return np.clip(a, -1.0, 1.0) * limits
