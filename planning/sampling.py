"""Sampling-based baselines: OMPL's optimising planners (BIT*, RRT*, AORRTC) on the same costmap.

The state space is OMPL's Dubins (forward only), Reeds-Shepp or SE2 space over the map's
extent; a state is valid when the footprint at its pose, padded by ``check_margin_m``,
touches no lethal cell (the lattice planner's footprint check), and the final dense path is
checked again without the padding. The objective is path length plus the integral of the
state cost ``cost_penalty n``, which is what ``StateCostIntegralObjective`` with motion-cost
interpolation computes (see ``LengthPlusCellCost`` for why it is written on a path-length
objective): ``∫ (1 + cost_penalty n) ds``, the lattice's raw traversal cost in metres
without the retrospective discount (which would make OMPL's length heuristic
inadmissible). The solution is shortcut with :class:`ompl.geometric.PathSimplifier` (kept
only when that lowers the cost) and interpolated densely.

AORRTC needs a symmetric space (Reeds-Shepp or SE2): with the asymmetric Dubins space
OMPL 2.0.1 crashes, so that combination is refused.

These planners call Python for every validity check and state cost, so they are slow
(~10^4 to 10^5 checks per second): they are a baseline, not the planner.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from common.angles import wrap_angle
from common.config import ConfigMixin
from planning.costmap import Costmap
from planning.errors import FailureKind, PlanningError
from planning.lattice_types import PlanResult, path_length

PLANNERS = ("bitstar", "rrtstar", "aorrtc")


SPACES = ("dubins", "reeds_shepp", "se2")
_SEEDED: list[int] = []  # OMPL's RNG is process-global: remember that it was seeded


@dataclass(frozen=True)
class SamplingConfig(ConfigMixin):
    """Settings of a sampling baseline."""

    planner: str = "bitstar"
    time_limit_s: float = 1.0
    state_space: str = "dubins"
    turning_radius_m: float = 0.5
    cost_penalty: float = 2.0
    retrospective_penalty: float = 0.015
    goal_tolerance_m: float = 0.25
    simplify: bool = True
    seed: int | None = 0
    check_resolution_m: float = 0.05  #: spacing of validity checks along motions
    check_margin_m: float = 0.05  #: footprint padding for OMPL's checks, so poses between checks stay clear
    ompl_log_level: str = "none"  #: OMPL's console messages: none, error, warn, info, debug

    def __post_init__(self) -> None:
        if self.planner not in PLANNERS:
            raise ValueError(f"SamplingConfig.planner must be one of {PLANNERS}, got {self.planner!r}")
        if self.state_space not in SPACES:
            raise ValueError(f"SamplingConfig.state_space must be one of {SPACES}, got {self.state_space!r}")
        if self.planner == "aorrtc" and self.state_space == "dubins":
            raise ValueError(
                "SamplingConfig: AORRTC grows trees from both ends and needs a symmetric space; with "
                "OMPL 2.0.1's asymmetric Dubins space it crashes. Use state_space 'reeds_shepp' or 'se2'"
            )
        if self.ompl_log_level.lower() not in ("none", "error", "warn", "info", "debug"):
            raise ValueError(
                f"SamplingConfig.ompl_log_level {self.ompl_log_level!r} is not one of none, error, warn, info, debug"
            )
        if not self.check_margin_m >= 0:
            raise ValueError(f"SamplingConfig.check_margin_m must be >= 0, got {self.check_margin_m}")
        for name in ("time_limit_s", "turning_radius_m", "goal_tolerance_m", "check_resolution_m"):
            if not getattr(self, name) > 0:
                raise ValueError(f"SamplingConfig.{name} must be positive, got {getattr(self, name)}")


class SamplingPlanner:
    """Plan on a :class:`Costmap` with one of OMPL's optimising planners."""

    def __init__(self, costmap: Costmap, config: SamplingConfig | None = None) -> None:
        self.costmap = costmap
        self.config = config or SamplingConfig()
        margin = costmap.config.footprint_padding_m + self.config.check_margin_m
        padded = dataclasses.replace(costmap.config, footprint_padding_m=margin)
        stack = Costmap(
            costmap.cost, costmap.lethal, costmap.origin_xy, costmap.resolution_m, padded
        ).footprint_lethal_stack(0)
        self._lethal_bytes = np.ascontiguousarray(stack).reshape(-1).view(np.uint8).tobytes()
        self._cost_list = costmap.cost.reshape(-1).tolist()

    def plan(self, start_xyyaw: Any, goal_xyyaw: Any) -> PlanResult:
        """Plan for ``config.time_limit_s`` seconds; returns a :class:`PlanResult` (cost in metres)."""
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        cfg, cm = self.config, self.costmap
        t0 = time.perf_counter()
        ou.setLogLevel(getattr(ou, "LOG_" + cfg.ompl_log_level.upper()))
        if cfg.seed is not None and not _SEEDED:
            # OMPL's generator is process-wide and can be seeded once, before first use
            ou.RNG.setSeed(int(cfg.seed) + 1)
            _SEEDED.append(int(cfg.seed))
        start = np.asarray(start_xyyaw, dtype=np.float64).reshape(-1)
        goal = np.asarray(goal_xyyaw, dtype=np.float64).reshape(-1)
        for name, pose in (("start", start), ("goal", goal)):
            if pose.shape != (3,) or not np.all(np.isfinite(pose)):
                raise PlanningError(f"{name} must be three finite numbers x, y, yaw; got {pose.tolist()}")
            if not bool(cm.in_bounds(pose[0], pose[1])):
                raise PlanningError(f"{name} ({pose[0]:.2f}, {pose[1]:.2f}) is off the map", FailureKind.OFF_MAP)
            if bool(cm.pose_lethal(*pose)):
                raise PlanningError(
                    f"{name} ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) is in collision", FailureKind.IN_COLLISION
                )
        if cfg.state_space == "dubins":
            space = ob.DubinsStateSpace(cfg.turning_radius_m, False)
        elif cfg.state_space == "reeds_shepp":
            space = ob.ReedsSheppStateSpace(cfg.turning_radius_m)
        else:
            space = ob.SE2StateSpace()
        x0, x1, y0, y1 = cm.extent
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, x0)
        bounds.setHigh(0, x1)
        bounds.setLow(1, y0)
        bounds.setHigh(1, y1)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ox, oy, res = float(cm.origin_xy[0]), float(cm.origin_xy[1]), cm.resolution_m
        nx, ny = cm.shape
        bins = cm.config.footprint_bins
        plane = nx * ny
        lethal, costs = self._lethal_bytes, self._cost_list
        two_pi = 2 * math.pi

        def cell(s) -> int:  # type: ignore[no-untyped-def]
            ix, iy = int((s.getX() - ox) // res), int((s.getY() - oy) // res)
            if ix < 0 or iy < 0 or ix >= nx or iy >= ny:
                return -1
            return ix * ny + iy

        def valid(s) -> bool:  # type: ignore[no-untyped-def]
            c = cell(s)
            if c < 0:
                return False
            b = int(round(s.getYaw() / two_pi * bins)) % bins
            return lethal[b * plane + c] == 0

        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        extent = max(space.getMaximumExtent(), 1e-9)
        si.setStateValidityCheckingResolution(min(0.5, cfg.check_resolution_m / extent))
        penalty = cfg.cost_penalty
        step = res
        tmp = space.allocState()

        def state_cost(s) -> float:  # type: ignore[no-untyped-def]
            c = cell(s)
            return penalty * (costs[c] if c >= 0 else 1.0)

        class LengthPlusCellCost(ob.PathLengthOptimizationObjective):
            """Length + trapezoidal integral of ``cost_penalty n`` along the motion.

            This is what ``StateCostIntegralObjective(si, True)`` plus a path-length objective
            computes; OMPL 2.0.1's Python bindings give StateCostIntegralObjective no
            trampoline (a Python ``stateCost`` override is never called from C++), so the
            integral is computed here on a path-length objective, which keeps OMPL's
            admissible length heuristic for informed sampling.
            """

            def motionCost(self, s1, s2):  # type: ignore[no-untyped-def]
                d = space.distance(s1, s2)
                k = max(1, int(math.ceil(d / step)))
                prev = state_cost(s1)
                total = 0.0
                for i in range(1, k + 1):
                    if i == k:
                        cur = state_cost(s2)
                    else:
                        space.interpolate(s1, s2, i / k, tmp)
                        cur = state_cost(tmp)
                    total += 0.5 * (prev + cur)
                    prev = cur
                return ob.Cost(d + total * d / k)

            def motionCostHeuristic(self, s1, s2):  # type: ignore[no-untyped-def]
                return ob.Cost(space.distance(s1, s2))

        objective = LengthPlusCellCost(si)
        objective.setCostThreshold(ob.Cost(0.0))  # never "good enough": use the whole time
        ss.setOptimizationObjective(objective)
        a, b = space.allocState(), space.allocState()
        for st, pose in ((a, start), (b, goal)):
            st.setX(float(pose[0]))
            st.setY(float(pose[1]))
            st.setYaw(float(pose[2]))
        ss.setStartAndGoalStates(a, b, cfg.goal_tolerance_m)
        planner = {"bitstar": og.BITstar, "rrtstar": og.RRTstar, "aorrtc": og.AORRTC}[cfg.planner](si)
        ss.setPlanner(planner)
        status = str(ss.solve(cfg.time_limit_s))
        if status != "Exact solution" or not ss.haveExactSolutionPath():
            ms = (time.perf_counter() - t0) * 1e3
            if status in ("Approximate solution", "Timeout"):
                return PlanResult(
                    "timed_out",
                    f"{cfg.planner}: no exact solution within {cfg.time_limit_s:g} s (OMPL: {status})",
                    plan_ms=ms,
                )
            return PlanResult("not_found", f"{cfg.planner}: OMPL reports {status!r}", plan_ms=ms)
        path = ss.getSolutionPath()
        cost = float(path.cost(objective).value())
        if cfg.simplify:
            # the simplifier's vertex reduction looks at validity, not cost: keep it only if it helps
            trial = og.PathGeometric(path)
            og.PathSimplifier(si, ss.getGoal(), objective).partialShortcutPath(trial)
            trial_cost = float(trial.cost(objective).value())
            if trial_cost < cost:
                path, cost = trial, trial_cost
        path.interpolate(max(2, int(math.ceil(path.length() / (res / 2)))))
        poses = np.array(
            [[s.getX(), s.getY(), s.getYaw()] for s in (path.getState(i) for i in range(path.getStateCount()))]
        )
        poses[:, 2] = wrap_angle(poses[:, 2])
        if (
            np.hypot(*(poses[0, :2] - start[:2])) > 1e-6
            or np.hypot(*(poses[-1, :2] - goal[:2])) > cfg.goal_tolerance_m + 1e-6
        ):
            return PlanResult(
                "not_found",
                f"{cfg.planner} returned a path that does not join start and goal",
                plan_ms=(time.perf_counter() - t0) * 1e3,
            )
        if np.any(cm.pose_lethal(poses[:, 0], poses[:, 1], poses[:, 2])):
            return PlanResult(
                "not_found",
                f"{cfg.planner}'s path touches a lethal cell between validity checks",
                plan_ms=(time.perf_counter() - t0) * 1e3,
            )
        return PlanResult(
            "found",
            f"{cfg.planner} exact solution",
            poses,
            cost,
            path_length(poses),
            0,
            (time.perf_counter() - t0) * 1e3,
        )
