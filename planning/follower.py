"""A regulated pure-pursuit path follower for a legged base (after Macenski et al.'s RPP in Nav2).

Given the base pose and a path of poses it returns a velocity command ``(vx, vy, wz)`` in
the base frame:

* the carrot is the first path pose beyond ``lookahead_m`` after the pose closest to the
  robot (the last pose when none is that far);
* if the carrot lies more than ``rotate_to_heading_min_angle_rad`` off the heading the
  base turns in place towards it (a Go2 can);
* otherwise ``vx`` is slowed where the pursuit curvature's radius is below
  ``regulated_min_radius_m`` and within ``approach_dist_m`` of the goal, and
  ``wz = vx * curvature``; limits keep the curvature when ``wz`` saturates;
* with ``use_lateral`` the base also strafes (``vy``) towards the path in the last
  ``approach_dist_m``, which helps it stop on the goal;
* within ``goal_tolerance_m`` of the goal it stops translating and turns in place to the
  goal's yaw; :meth:`RegulatedPurePursuit.goal_reached` is then true once the yaw error is
  within ``yaw_tolerance_rad``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from common.angles import wrap_angle
from common.checks import check_positive
from common.config import ConfigMixin
from common.defaults import WALK_SPEED_M_S


@dataclass(frozen=True)
class FollowerConfig(ConfigMixin):
    """Limits and gains of the follower; defaults suit a Go2 trotting at <= 0.6 m/s.

    ``max_vx_m_s`` is the speed every acquisition walks at (:data:`common.defaults.WALK_SPEED_M_S`):
    the trials walk as the robot walked when it learned (version history: 0.6 before 2026-12-15).
    """

    max_vx_m_s: float = WALK_SPEED_M_S
    max_vy_m_s: float = 0.3
    max_wz_rad_s: float = 1.0
    lookahead_m: float = 0.6
    regulated_min_radius_m: float = 0.9
    min_vx_m_s: float = 0.1
    approach_dist_m: float = 0.8
    min_approach_vx_m_s: float = 0.05
    rotate_to_heading_min_angle_rad: float = 0.785
    rotate_gain: float = 2.0
    min_wz_rad_s: float = 0.1
    lateral_gain: float = 1.0
    use_lateral: bool = False
    goal_tolerance_m: float = 0.12
    yaw_tolerance_rad: float = 0.12

    def __post_init__(self) -> None:
        for key in (
            "max_vx_m_s",
            "max_vy_m_s",
            "max_wz_rad_s",
            "lookahead_m",
            "regulated_min_radius_m",
            "approach_dist_m",
            "rotate_gain",
            "goal_tolerance_m",
            "yaw_tolerance_rad",
        ):
            check_positive("FollowerConfig", key, getattr(self, key))
        if not 0 <= self.min_vx_m_s <= self.max_vx_m_s:
            raise ValueError("FollowerConfig.min_vx_m_s must lie in [0, max_vx_m_s]")
        if not 0 <= self.min_approach_vx_m_s <= self.max_vx_m_s:
            raise ValueError("FollowerConfig.min_approach_vx_m_s must lie in [0, max_vx_m_s]")


class RegulatedPurePursuit:
    """Stateless regulated pure pursuit: ``command(pose, path) -> (vx, vy, wz)``."""

    def __init__(self, config: FollowerConfig | None = None) -> None:
        self.config = config or FollowerConfig()

    def goal_reached(self, pose_xyyaw: Any, goal_xyyaw: Any) -> bool:
        """True when the pose is within the goal's position and yaw tolerances."""
        p, g = np.asarray(pose_xyyaw, float), np.asarray(goal_xyyaw, float)
        return (
            math.hypot(g[0] - p[0], g[1] - p[1]) <= self.config.goal_tolerance_m
            and abs(wrap_angle(g[2] - p[2])) <= self.config.yaw_tolerance_rad
        )

    def _rotate(self, error: float) -> tuple[float, float, float]:
        cfg = self.config
        wz = max(-cfg.max_wz_rad_s, min(cfg.max_wz_rad_s, cfg.rotate_gain * error))
        if abs(wz) < cfg.min_wz_rad_s:
            wz = math.copysign(cfg.min_wz_rad_s, error)
        return 0.0, 0.0, wz

    def command(self, pose_xyyaw: Any, path_poses: Any) -> tuple[float, float, float]:
        """Velocity command in the base frame for following ``path_poses`` (N, 3) from ``pose``."""
        cfg = self.config
        pose = np.asarray(pose_xyyaw, dtype=np.float64).reshape(-1)
        path = np.asarray(path_poses, dtype=np.float64)
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise ValueError(f"pose must be three finite numbers x, y, yaw; got {pose.tolist()}")
        if path.ndim != 2 or path.shape[1] < 2 or len(path) == 0:
            raise ValueError(f"path must be an (N, 3) array of poses, got shape {path.shape}")
        goal = path[-1]
        goal_yaw = float(goal[2]) if path.shape[1] > 2 else float(pose[2])
        d_goal = math.hypot(goal[0] - pose[0], goal[1] - pose[1])
        if d_goal <= cfg.goal_tolerance_m:
            err = wrap_angle(goal_yaw - pose[2])
            if abs(err) <= cfg.yaw_tolerance_rad:
                return 0.0, 0.0, 0.0
            return self._rotate(err)
        d = np.hypot(path[:, 0] - pose[0], path[:, 1] - pose[1])
        nearest = int(np.argmin(d))
        beyond = np.nonzero(d[nearest:] >= cfg.lookahead_m)[0]
        carrot = path[nearest + int(beyond[0])] if len(beyond) else goal
        c, s = math.cos(pose[2]), math.sin(pose[2])
        dx, dy = carrot[0] - pose[0], carrot[1] - pose[1]
        cx, cy = c * dx + s * dy, -s * dx + c * dy
        alpha = math.atan2(cy, cx)
        if abs(alpha) > cfg.rotate_to_heading_min_angle_rad:
            return self._rotate(alpha)
        l2 = max(cx * cx + cy * cy, 1e-9)
        kappa = 2.0 * cy / l2
        vx = cfg.max_vx_m_s
        if abs(kappa) > 1e-9 and 1.0 / abs(kappa) < cfg.regulated_min_radius_m:
            vx *= (1.0 / abs(kappa)) / cfg.regulated_min_radius_m
        vx = max(vx, cfg.min_vx_m_s)
        if d_goal < cfg.approach_dist_m:
            vx = min(vx, max(cfg.max_vx_m_s * d_goal / cfg.approach_dist_m, cfg.min_approach_vx_m_s))
        wz = vx * kappa
        if abs(wz) > cfg.max_wz_rad_s:
            wz = math.copysign(cfg.max_wz_rad_s, wz)
            vx = abs(wz / kappa)
        vy = 0.0
        if cfg.use_lateral and d_goal < cfg.approach_dist_m:
            vy = max(-cfg.max_vy_m_s, min(cfg.max_vy_m_s, cfg.lateral_gain * cy * min(1.0, d_goal / cfg.lookahead_m)))
        return float(vx), float(vy), float(wz)
