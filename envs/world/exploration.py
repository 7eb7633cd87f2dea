"""Exploration routes that cover every surface of a scenario, and a simple waypoint follower.

Data collection (``go2trav collect``) and map building (``go2trav map``) walk the robot
through every surface so that each is represented in the dataset. The route visits the
surfaces in turn (shuffled per round by the seed); in each visit it picks a point deep
inside a region of that surface (weighted by the distance to the region's border, so the
robot walks well into it), staying ``edge_margin_m`` away from the world's edge and walls.
The follower is a heading controller: it turns toward the waypoint and walks forward
faster the better it is aligned. Ground truth is used only to choose where to walk, never
as a training input.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from common.angles import wrap_angle
from common.defaults import WALK_SPEED_M_S
from envs.world.groundtruth import GroundTruth


@dataclass(frozen=True)
class ExplorationConfig:
    resolution_m: float = 0.1
    edge_margin_m: float = 1.0
    border_margin_m: float = 0.5  # how far inside a surface region a waypoint must lie
    reach_m: float = 0.35  # waypoint counts as reached within this distance
    max_speed_mps: float = WALK_SPEED_M_S
    max_yaw_rate: float = 0.8
    yaw_gain: float = 1.5


class ExplorationRoute:
    """An endless, seeded sequence of waypoints that visits every surface in turn
    (or only ``surfaces``, when given)."""

    def __init__(
        self,
        ground_truth: GroundTruth,
        seed: int = 0,
        config: ExplorationConfig = ExplorationConfig(),
        surfaces: tuple[str, ...] | None = None,
    ) -> None:
        self.gt = ground_truth
        self.config = config
        self.rng = np.random.default_rng(seed)
        res = config.resolution_m
        labels = ground_truth.label_raster(res)
        free = ~ground_truth.wall_raster(res)
        nx, ny = labels.shape
        edge = int(math.ceil(config.edge_margin_m / res))
        inner = np.zeros_like(free)
        inner[edge : nx - edge, edge : ny - edge] = True
        free &= inner
        self._candidates: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        wanted = range(len(ground_truth.surface_names))
        if surfaces is not None:
            unknown = sorted(set(surfaces) - set(ground_truth.surface_names))
            if unknown:
                raise ValueError(
                    f"surfaces {unknown} are not in the scenario ({', '.join(ground_truth.surface_names)})"
                )
            wanted = [ground_truth.surface_names.index(n) for n in surfaces]
        for lab in wanted:
            mask = ((labels == lab) & free).astype(np.uint8)
            if not mask.any():
                continue
            dist = cv2.distanceTransform(np.pad(mask, 1), cv2.DIST_L2, 5)[1:-1, 1:-1] * res
            ok = dist >= min(config.border_margin_m, float(dist.max()) * 0.999)
            ix, iy = np.nonzero(ok)
            weight = dist[ix, iy]
            self._candidates[lab] = (np.stack([(ix + 0.5) * res, (iy + 0.5) * res], 1), weight / weight.sum())
        if not self._candidates:
            raise ValueError("the scenario leaves no walkable area away from its edges and walls")
        self._queue: list[int] = []

    @property
    def surfaces(self) -> tuple[str, ...]:
        """Surfaces the route visits (those with walkable area)."""
        return tuple(self.gt.surface_names[k] for k in sorted(self._candidates))

    def next_waypoint(self) -> np.ndarray:
        """The next waypoint (x, y) in odom."""
        if not self._queue:
            self._queue = list(self.rng.permutation(sorted(self._candidates)))
        lab = int(self._queue.pop(0))
        pts, w = self._candidates[lab]
        return pts[self.rng.choice(len(pts), p=w)].copy()


class WaypointFollower:
    """Turn toward the waypoint, walk forward when aligned: returns (vx, vy, wz) in the base frame."""

    def __init__(self, route: ExplorationRoute) -> None:
        self.route = route
        self.config = route.config
        self.target = route.next_waypoint()
        self.reached = 0

    def command(self, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        c = self.config
        if math.hypot(self.target[0] - x, self.target[1] - y) < c.reach_m:
            self.target = self.route.next_waypoint()
            self.reached += 1
        heading = math.atan2(self.target[1] - y, self.target[0] - x)
        err = wrap_angle(heading - yaw)
        wz = float(np.clip(c.yaw_gain * err, -c.max_yaw_rate, c.max_yaw_rate))
        vx = c.max_speed_mps * max(0.0, math.cos(err)) ** 3
        return vx, 0.0, wz
