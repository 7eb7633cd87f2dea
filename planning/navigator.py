"""Navigation logic of the closed loop, array-only, in the manner of Nav2's BT navigator.

A :class:`Navigator` is asked for a velocity command at every command tick with the robot's
pose (x, y, yaw in odom) and the sim time. It holds what Nav2 splits over its servers:

* the **goal checker**: inside ``goal_tol_m`` and ``goal_tol_rad`` the goal is reached and
  the command is zero (Nav2's ``SimpleGoalChecker``);
* the **planner server**: the global plan is recomputed at ``replan_hz`` or at once when
  the current path crosses a lethal cell; a new path replaces a valid one only if it is at
  least ``switch_margin`` (10 %) cheaper than what is left of it, both charged on the current
  costmap (:func:`planning.evaluate.path_cost_integral`), so the robot does not flip-flop
  between near-equal detours;
* the **controller server**: regulated pure pursuit (:mod:`planning.follower`) follows the path;
* **rotate-to-heading**: within ``final_rotate_m`` of the goal the robot no longer replans
  and turns in place to the goal heading (gain ``FollowerConfig.rotate_gain``, clipped to
  ``rotate_max_wz_rad_s``).

Planning failures are counted by :class:`planning.errors.FailureKind`. The costmap is either
fixed (a :class:`~planning.costmap.Costmap`) or fetched afresh at every replan (a callable
returning one), e.g. from a growing traversability map. No simulator is involved, so a
Gymnasium env or an RL wrapper can drive the same navigator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from common.angles import wrap_angle
from common.config import ConfigMixin
from planning.costmap import Costmap
from planning.errors import FailureKind, PlanningError
from planning.evaluate import path_cost_integral
from planning.follower import FollowerConfig, RegulatedPurePursuit
from planning.lattice import LatticeConfig, LatticePlanner
from planning.primitives import MotionPrimitives, generate_primitives


@dataclass(frozen=True)
class NavigatorConfig(ConfigMixin):
    """Replan policy, goal checker and rotate-to-heading of the closed loop (paper, Sec. IV-D)."""

    replan_hz: float = 1.0
    goal_tol_m: float = 0.2
    goal_tol_rad: float = 0.25
    final_rotate_m: float = 0.15  # within this of the goal, only turn in place to its heading
    rotate_max_wz_rad_s: float = 0.8  # turn-rate limit of that final rotation
    switch_margin: float = 0.1  # a replan replaces a valid path only if >= 10 % cheaper
    turning_radius_m: float = 0.5  # lattice motion primitives
    motion_model: str = "diff"
    num_headings: int = 16
    planner: LatticeConfig = LatticeConfig(max_planning_time_s=2.0)
    follower: FollowerConfig = FollowerConfig()

    def __post_init__(self) -> None:
        from common.checks import check_positive

        for key in ("replan_hz", "goal_tol_m", "goal_tol_rad", "rotate_max_wz_rad_s", "turning_radius_m"):
            check_positive("NavigatorConfig", key, getattr(self, key))
        for key in ("final_rotate_m", "switch_margin"):
            check_positive("NavigatorConfig", key, getattr(self, key), allow_zero=True)
        if self.switch_margin >= 1:
            raise ValueError(f"NavigatorConfig.switch_margin must be < 1, got {self.switch_margin}")


@dataclass
class NavigatorStats:
    """What the navigator did: planning calls, failures by kind, planning times."""

    replans: int = 0
    failed_plans: int = 0
    failures: dict = field(default_factory=dict)  # FailureKind -> count
    plan_ms: list = field(default_factory=list)

    def failure_counts(self) -> dict[str, int]:
        """Failures keyed by :class:`FailureKind` value (JSON-ready)."""
        return {k.value: n for k, n in self.failures.items()}

    def _fail(self, kind: FailureKind) -> None:
        self.failed_plans += 1
        self.failures[kind] = self.failures.get(kind, 0) + 1


def is_cheaper(costmap: Costmap, new_path: np.ndarray, old_path: np.ndarray, pose: np.ndarray, margin: float) -> bool:
    """Whether ``new_path`` is cheaper than what is left of ``old_path`` by ``margin``, both charged
    on ``costmap``; an old path that crosses lethal cells is always replaced."""
    nearest = int(np.argmin(np.hypot(old_path[:, 0] - pose[0], old_path[:, 1] - pose[1])))
    rest = np.vstack([pose[None, :], old_path[nearest:]])
    old_cost = path_cost_integral(costmap, rest)
    return not math.isfinite(old_cost) or path_cost_integral(costmap, new_path) < (1.0 - margin) * old_cost


class Navigator:
    """Global plan + replan policy + path follower + goal checker + rotate-to-heading."""

    def __init__(
        self,
        config: NavigatorConfig,
        goal_xyyaw,
        costmap: Costmap | Callable[[], Costmap],
        resolution_m: float | None = None,
        primitives: MotionPrimitives | None = None,
    ) -> None:
        self.config = config
        self.goal = np.asarray(goal_xyyaw, dtype=float).reshape(3)
        self._costmap_fn = costmap if callable(costmap) and not isinstance(costmap, Costmap) else None
        if primitives is None:
            res = (
                resolution_m
                if resolution_m is not None
                else (costmap.resolution_m if isinstance(costmap, Costmap) else None)
            )
            if res is None:
                raise ValueError("Navigator needs resolution_m (or primitives) when the costmap is a callable")
            primitives = generate_primitives(res, config.turning_radius_m, config.motion_model, config.num_headings)
        self.primitives = primitives
        self.follower = RegulatedPurePursuit(config.follower)
        self.planner: LatticePlanner | None = (
            None if self._costmap_fn is not None else LatticePlanner(costmap, primitives, config.planner)
        )
        self.path: np.ndarray | None = None
        self.succeeded = False
        self.stats = NavigatorStats()
        self._next_replan = 0.0

    def goal_errors(self, pose) -> tuple[float, float]:
        """Distance (m) and absolute heading error (rad) from ``pose`` to the goal."""
        pose = np.asarray(pose, dtype=float)
        return math.hypot(*(self.goal[:2] - pose[:2])), abs(wrap_angle(self.goal[2] - pose[2]))

    def _path_invalid(self) -> bool:
        p = self.path
        return (
            p is not None
            and self.planner is not None
            and bool(self.planner.costmap.pose_lethal(p[:, 0], p[:, 1], p[:, 2]).any())
        )

    def _replan(self, pose: np.ndarray, invalid: bool) -> None:
        cfg, goal = self.config, self.goal
        if self._costmap_fn is not None:
            self.planner = LatticePlanner(self._costmap_fn(), self.primitives, cfg.planner)
        try:
            result = self.planner.plan(pose, goal)
        except PlanningError as exc:
            self.stats._fail(exc.kind)
            return
        self.stats.plan_ms.append(result.plan_ms)
        self.stats.replans += 1
        if not (result.found and len(result.poses)):
            self.stats._fail(FailureKind.from_status(result.status))
            return
        new_path = result.poses
        if np.hypot(*(new_path[-1, :2] - goal[:2])) > 1e-3:
            # the search stops within its goal tolerance: finish at the goal itself
            new_path = np.vstack([new_path, goal[None, :]])
        if (
            self.path is None
            or invalid
            or is_cheaper(self.planner.costmap, new_path, self.path, pose, cfg.switch_margin)
        ):
            self.path = new_path

    def command(self, t: float, pose_xyyaw) -> tuple[float, float, float]:
        """Velocity command (vx, vy, wz) in the base frame for the pose at sim time ``t``."""
        cfg, goal = self.config, self.goal
        pose = np.asarray(pose_xyyaw, dtype=float).reshape(3)
        d_goal = math.hypot(*(goal[:2] - pose[:2]))
        # goal checker: inside both tolerances ends the navigation (as Nav2's goal checker does)
        if d_goal <= cfg.goal_tol_m and abs(wrap_angle(goal[2] - pose[2])) <= cfg.goal_tol_rad:
            self.succeeded = True
            return 0.0, 0.0, 0.0
        invalid = self._path_invalid()
        if d_goal > cfg.final_rotate_m and (t + 1e-9 >= self._next_replan or self.path is None or invalid):
            self._next_replan = t + 1.0 / cfg.replan_hz
            self._replan(pose, invalid)
        if d_goal <= cfg.final_rotate_m:
            # inside the position tolerance: turn in place to the goal heading instead of
            # replanning a loop to approach it again (a rotate-to-goal-heading behaviour)
            lim = cfg.rotate_max_wz_rad_s
            return 0.0, 0.0, float(np.clip(cfg.follower.rotate_gain * wrap_angle(goal[2] - pose[2]), -lim, lim))
        return self.follower.command(pose, self.path) if self.path is not None else (0.0, 0.0, 0.0)
