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

Planning failures are counted by :class:`planning.errors.FailureKind`. A start or goal on
learned-lethal cells is planned from (to) the nearest free pose, and when a plan fails with no
valid path left, Nav2-style recoveries (clear around the robot, back up, spin, clear the whole
costmap) run in turn (round robin);
both are counted by :class:`planning.recovery.RecoveryKind` (see :mod:`planning.recovery`).
The costmap is either
fixed (a :class:`~planning.costmap.Costmap`) or fetched afresh at every replan (a callable
returning one), e.g. from a growing traversability map. No simulator is involved, so a
Gymnasium env or an RL wrapper can drive the same navigator.
"""

from __future__ import annotations

import math
import time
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
from planning.primitives import HEADING_COUNTS, MOTION_MODELS, MotionPrimitives, generate_primitives
from planning.recovery import Recoveries, RecoveryConfig, RecoveryKind, nearest_free_pose, segment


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
    recovery: RecoveryConfig = RecoveryConfig()

    def __post_init__(self) -> None:
        from common.checks import check_positive

        for key in ("replan_hz", "goal_tol_m", "goal_tol_rad", "rotate_max_wz_rad_s", "turning_radius_m"):
            check_positive("NavigatorConfig", key, getattr(self, key))
        for key in ("final_rotate_m", "switch_margin"):
            check_positive("NavigatorConfig", key, getattr(self, key), allow_zero=True)
        if self.switch_margin >= 1:
            raise ValueError(f"NavigatorConfig.switch_margin must be < 1, got {self.switch_margin}")
        if self.motion_model not in MOTION_MODELS:  # the primitives are generated when a trial starts
            raise ValueError(f"NavigatorConfig.motion_model must be one of {MOTION_MODELS}, got {self.motion_model!r}")
        if self.num_headings not in HEADING_COUNTS:
            raise ValueError(f"NavigatorConfig.num_headings must be one of {HEADING_COUNTS}, got {self.num_headings}")


@dataclass
class NavigatorStats:
    """What the navigator did: planning calls, failures by kind, planning times, recoveries by kind.

    ``plan_ms``: each successful search's own time (:attr:`PlanResult.plan_ms`); ``replan_ms``:
    the wall time of every planning request, successful or not, with what it builds first (the
    costmap of the current map, relocation checks, the planner and its footprint stack)."""

    replans: int = 0
    failed_plans: int = 0
    failures: dict = field(default_factory=dict)  # FailureKind -> count
    plan_ms: list = field(default_factory=list)
    replan_ms: list = field(default_factory=list)
    recoveries: dict = field(default_factory=dict)  # RecoveryKind value -> count

    def failure_counts(self) -> dict[str, int]:
        """Failures keyed by :class:`FailureKind` value (JSON-ready)."""
        return {k.value: n for k, n in self.failures.items()}

    def recovery_counts(self) -> dict[str, int]:
        """Recoveries keyed by :class:`~planning.recovery.RecoveryKind` value (JSON-ready)."""
        return dict(self.recoveries)

    def _fail(self, kind: FailureKind) -> None:
        self.failed_plans += 1
        self.failures[kind] = self.failures.get(kind, 0) + 1


def nearest_index(path: np.ndarray, pose: np.ndarray) -> int:
    """Index of the path's pose nearest to ``pose`` in position: where what is left of the path starts."""
    return int(np.argmin(np.hypot(path[:, 0] - pose[0], path[:, 1] - pose[1])))


def is_cheaper(costmap: Costmap, new_path: np.ndarray, old_path: np.ndarray, pose: np.ndarray, margin: float) -> bool:
    """Whether ``new_path`` is cheaper than what is left of ``old_path`` by ``margin``, both charged
    on ``costmap``; an old path that crosses lethal cells is always replaced."""
    rest = np.vstack([pose[None, :], old_path[nearest_index(old_path, pose) :]])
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
        self._fixed = self.planner  # the fixed costmap's planner (warm replans), kept beside softened ones
        self.path: np.ndarray | None = None
        self.succeeded = False
        self.stats = NavigatorStats()
        self.recovery = Recoveries(config.recovery)
        self.stats.recoveries = self.recovery.counts
        self._next_replan = 0.0
        self._failed = False

    def goal_errors(self, pose) -> tuple[float, float]:
        """Distance (m) and absolute heading error (rad) from ``pose`` to the goal."""
        pose = np.asarray(pose, dtype=float)
        return math.hypot(*(self.goal[:2] - pose[:2])), abs(wrap_angle(self.goal[2] - pose[2]))

    def _path_invalid(self, pose: np.ndarray) -> bool:
        """Whether what is left of the path, from its pose nearest the robot on, touches a lethal
        cell (as Nav2's planner server checks a path): ground already walked over does not count."""
        p = self.path
        if p is None or self.planner is None:
            return False
        rest = p[nearest_index(p, pose) :]
        return bool(self.planner.costmap.pose_lethal(rest[:, 0], rest[:, 1], rest[:, 2]).any())

    def _relocated(self, cm: Costmap, pose: np.ndarray, kind: RecoveryKind, toward) -> np.ndarray | None:
        """The nearest free pose of a pose whose footprint touches learned-lethal cells only, else None."""
        cfg = self.config.recovery
        if not cfg.relocate or not bool(cm.in_bounds(pose[0], pose[1])) or not bool(cm.pose_lethal(*pose)):
            return None
        if (cm.footprint_mask(pose) & cm.hard_lethal).any():
            return None  # a wall under the footprint: no relocation, the plan fails as in_collision
        free = nearest_free_pose(cm, pose, cfg.relocate_max_m, self.primitives.heading_angles, toward)
        if free is not None:
            self.recovery.count(kind)
        return free

    def _costmap_now(self, t: float, pose: np.ndarray) -> tuple[Costmap, bool]:
        """The costmap of this replan, with the cleared disc softened; True if it is the fixed map unchanged."""
        base = self._costmap_fn() if self._costmap_fn is not None else self._fixed.costmap
        region = self.recovery.clear_region(base, t, pose)
        cm = base if region is None else base.soften(region)
        return cm, cm is base and self._costmap_fn is None

    def _replan(self, t: float, pose: np.ndarray, invalid: bool) -> bool:
        """One planning request; True if it produced a path (the current one may be kept)."""
        cfg, goal = self.config, self.goal
        cm, fixed = self._costmap_now(t, pose)
        spacing = cm.resolution_m / 2
        start, target, head, tail = pose, goal, np.empty((0, 3)), np.empty((0, 3))
        # learned scores are costs, never walls, under the footprints of the moved-over segments
        moved = self._relocated(cm, goal, RecoveryKind.GOAL_RELOCATED, None)
        if moved is not None:
            target, tail = moved, segment(moved, goal, spacing)[1:]
            cm, fixed = cm.soften(cm.footprint_mask(np.vstack([moved, tail]))), False
            approach = segment(pose, goal, spacing)
            if math.hypot(*(pose[:2] - goal[:2])) <= math.hypot(*(moved[:2] - goal[:2])) + spacing and not bool(
                cm.pose_lethal(approach[:, 0], approach[:, 1], approach[:, 2]).any()
            ):
                # on the final approach inside the softened corridor: straight on to the goal
                self.planner = LatticePlanner(cm, self.primitives, cfg.planner)
                self.path = approach
                return True
        moved = self._relocated(cm, pose, RecoveryKind.START_RELOCATED, goal[:2])
        if moved is not None:
            start, head = moved, segment(pose, moved, spacing)[:-1]
            cm, fixed = cm.soften(cm.footprint_mask(np.vstack([head, moved]))), False
        self.planner = self._fixed if fixed else LatticePlanner(cm, self.primitives, cfg.planner)
        try:
            result = self.planner.plan(start, target)
        except PlanningError as exc:
            self.stats._fail(exc.kind)
            return False
        self.stats.plan_ms.append(result.plan_ms)
        self.stats.replans += 1
        if not (result.found and len(result.poses)):
            self.stats._fail(FailureKind.from_status(result.status))
            return False
        new_path = np.vstack([head, result.poses, tail])
        if np.hypot(*(new_path[-1, :2] - goal[:2])) > 1e-3:
            # the search stops within its goal tolerance: finish at the goal itself
            new_path = np.vstack([new_path, goal[None, :]])
        if (
            self.path is None
            or invalid
            or len(head) + len(tail) > 0  # the old path's softened segments hold only on the old costmap
            or is_cheaper(self.planner.costmap, new_path, self.path, pose, cfg.switch_margin)
        ):
            self.path = new_path
        return True

    def command(self, t: float, pose_xyyaw) -> tuple[float, float, float]:
        """Velocity command (vx, vy, wz) in the base frame for the pose at sim time ``t``."""
        cfg, goal = self.config, self.goal
        pose = np.asarray(pose_xyyaw, dtype=float).reshape(3)
        d_goal = math.hypot(*(goal[:2] - pose[:2]))
        # goal checker: inside both tolerances ends the navigation (as Nav2's goal checker does)
        if d_goal <= cfg.goal_tol_m and abs(wrap_angle(goal[2] - pose[2])) <= cfg.goal_tol_rad:
            self.succeeded = True
            return 0.0, 0.0, 0.0
        recovering = self.recovery.command(t, pose)
        if recovering is not None:
            return recovering
        invalid = self._path_invalid(pose)
        # after a failed plan with no path, the next attempt waits for the replan period (or the
        # end of a recovery behaviour) instead of failing again at every tick
        due = t + 1e-9 >= self._next_replan or (self.path is None and not self._failed)
        if d_goal > cfg.final_rotate_m and (due or invalid):
            self._next_replan = t + 1.0 / cfg.replan_hz
            t0 = time.perf_counter()
            self._failed = not self._replan(t, pose, invalid)
            self.stats.replan_ms.append((time.perf_counter() - t0) * 1e3)
            if self._failed and (self.path is None or invalid):
                # no valid path to follow: the next recovery behaviour (Nav2's RecoveryNode)
                self.path = None
                cm = self.planner.costmap if self.planner is not None else None
                if self.recovery.start_next(t, pose, cm, goal):
                    self._next_replan = t  # replan as soon as the behaviour ends
                recovering = self.recovery.command(t, pose)
                if recovering is not None:
                    return recovering
        if d_goal <= cfg.final_rotate_m:
            # inside the position tolerance: turn in place to the goal heading instead of
            # replanning a loop to approach it again (a rotate-to-goal-heading behaviour)
            lim = cfg.rotate_max_wz_rad_s
            return 0.0, 0.0, float(np.clip(cfg.follower.rotate_gain * wrap_angle(goal[2] - pose[2]), -lim, lim))
        return self.follower.command(pose, self.path) if self.path is not None else (0.0, 0.0, 0.0)
