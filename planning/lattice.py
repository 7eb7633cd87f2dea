"""A state-lattice A* in the manner of Nav2's SMAC State Lattice planner.

States are (cell, heading index); a state's pose is its cell centre and the heading's
angle. Expanding a state applies the primitives of its heading. A primitive's cost uses
the maximum normalised cell cost ``n`` under its (densified) poses, and any pose whose
footprint touches a lethal cell or leaves the map invalidates it. With ``L`` the primitive's
length in cells (SMAC's traversal cost, ``node_lattice.cpp``):

* rotation in place: ``rotation_penalty (1 + cost_penalty n)``;
* otherwise ``raw = L ((1 - retrospective_penalty) + cost_penalty n)``; straight: ``raw``;
  turn in the parent's direction, or after a straight move or sideways move: ``raw *
  non_straight_penalty``; turn against the parent's: ``raw * (non_straight_penalty +
  change_penalty)``; sideways (omni): ``raw * non_straight_penalty``.

(SMAC decides "same direction" from the primitives' ``left_turn`` flags, so a right turn
after a straight move pays the change penalty there; here no turn follows a straight one
"against" it. The change penalty makes costs depend on the parent, as in SMAC.)

Costs are in cells; :attr:`PlanResult.cost` is reported in metres (cells x resolution).
The heuristic is ``max(obstacle, distance)`` (see :mod:`planning.heuristics`). An analytic
expansion (an OMPL Dubins / SE2 curve to the exact goal pose, checked against the footprint
and ``analytic_expansion_max_cost``) is tried on the first expansion and then every
``max(ratio, h / ratio)`` expansions once the goal is within
``analytic_expansion_max_length_m``. Otherwise the search ends when it pops a state within
``goal_tolerance_m`` of the goal cell whose heading is within
``goal_heading_tolerance_bins`` of the goal's; start and goal are snapped to their cells
and nearest headings, and the returned poses begin with the exact start pose.

The planner is split along SMAC's files: this module is the search (``a_star.cpp``);
:mod:`planning.node_lattice` the nodes, primitives' sample tables and traversal costs
(``node_lattice.cpp``); :mod:`planning.analytic_expansion` the analytic expansion
(``analytic_expansion.cpp``); :mod:`planning.costmap` the footprint collision check
(``collision_checker.cpp``); :mod:`planning.heuristics` the heuristics; :mod:`planning.primitives`
the motion primitives.

The search's settings (:class:`LatticeConfig`) and its outcome (:class:`PlanResult`,
:func:`path_length`) live in :mod:`planning.lattice_types`, re-exported here.

Building a :class:`LatticePlanner` precomputes the footprint stack for its costmap
(~40 ms for 300 x 200 cells); build a new one when the map changes.

Speed: per heading the primitives' sample cells are precomputed as flat offsets into a
padded ``(footprint bins, nx, ny)`` cost stack whose lethal entries are ``inf``, so one
numpy gather and one ``maximum.reduceat`` cost all of a state's primitives; OMPL is
called only for the distance heuristic (once per generated state near the goal) and for
analytic expansions.
"""

from __future__ import annotations

import heapq
import math
import time
from typing import Any

import numpy as np

from common.angles import wrap_angle
from planning.analytic_expansion import analytic_expansion
from planning.costmap import Costmap
from planning.errors import FailureKind, PlanningError
from planning.heuristics import DistanceHeuristic, coarse_cost, lazy_dijkstra, obstacle_heuristic
from planning.lattice_types import LatticeConfig, PlanResult, path_length  # noqa: F401  (re-exported)
from planning.node_lattice import LatticeGraph, densify
from planning.primitives import MotionPrimitives

__all__ = ["FailureKind", "LatticeConfig", "LatticePlanner", "PlanResult", "PlanningError", "densify", "path_length"]


class LatticePlanner:
    """State-lattice A* over a :class:`Costmap` with a :class:`MotionPrimitives` set."""

    def __init__(self, costmap: Costmap, primitives: MotionPrimitives, config: LatticeConfig | None = None) -> None:
        primitives.check_resolution(costmap.resolution_m)
        self.costmap, self.primitives = costmap, primitives
        self.config = cfg = config or LatticeConfig()
        self.graph = LatticeGraph(costmap, primitives, cfg)
        self.H = primitives.num_headings
        self._blocked = self.graph._blocked
        self._prims = self.graph._prims
        model = cfg.distance_heuristic
        if model == "auto":
            model = "se2" if primitives.motion_model == "omni" else "dubins"
        self._dist = None if model == "none" else DistanceHeuristic(model, primitives.turning_radius_m)
        curve = model if model != "none" else ("se2" if primitives.motion_model == "omni" else "dubins")
        self._curve = self._dist if self._dist is not None else DistanceHeuristic(curve, primitives.turning_radius_m)
        #: the obstacle heuristic of the latest goal cell: ((gx, gy), lazy Dijkstra or flat array)
        self._hobs: tuple[tuple[int, int], Any] | None = None
        self._core = None
        if cfg.compiled_search and model != "reeds_shepp":
            from planning import compiled_search
            from planning import lattice_core as core

            kind = {"none": core.MODEL_NONE, "dubins": core.MODEL_DUBINS, "se2": core.MODEL_SE2}[model]
            gr = self.graph
            self._core = compiled_search.CompiledSearch(
                gr._tables,
                gr._stack,
                gr._cpad,
                costmap.shape,
                gr.pad,
                gr._nyp,
                costmap.origin_xy,
                costmap.resolution_m,
                primitives.heading_angles,
                kind,
                primitives.turning_radius_m,
            )

    # ------------------------------------------------------------------ helpers
    def _check_pose(self, name: str, pose: np.ndarray) -> None:
        cm = self.costmap
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            raise PlanningError(f"{name} must be three finite numbers x, y, yaw; got {pose.tolist()}")
        if not bool(cm.in_bounds(pose[0], pose[1])):
            x0, x1, y0, y1 = cm.extent
            raise PlanningError(
                f"{name} ({pose[0]:.2f}, {pose[1]:.2f}) is off the map [{x0:.2f}, {x1:.2f}] x [{y0:.2f}, {y1:.2f}]",
                FailureKind.OFF_MAP,
            )
        if bool(cm.pose_lethal(pose[0], pose[1], pose[2])):
            raise PlanningError(
                f"{name} ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) is in collision: the "
                "footprint touches a lethal cell or the map's edge",
                FailureKind.IN_COLLISION,
            )

    def state_pose(self, ix: int, iy: int, h: int) -> tuple[float, float, float]:
        """Pose of lattice state (ix, iy, heading index)."""
        return self.graph.state_pose(ix, iy, h)

    def successors(self, ix: int, iy: int, h: int, parent_turn: int = 0) -> list[tuple[int, int, int, float, int, int]]:
        """Valid moves from a state: ``(ix', iy', h', cost_cells, turn, primitive index)``."""
        return self.graph.successors(ix, iy, h, parent_turn)

    def _analytic(self, pose: tuple[float, float, float], goal: np.ndarray) -> tuple[np.ndarray, float] | None:
        return analytic_expansion(self._curve, self.costmap, self.config, pose, goal)

    # ------------------------------------------------------------------ search
    def plan(self, start_xyyaw: Any, goal_xyyaw: Any) -> PlanResult:
        """Plan from ``start`` to ``goal`` (x, y, yaw in odom); raises :class:`PlanningError` for bad poses."""
        t0 = time.perf_counter()
        cfg, cm, H, res = self.config, self.costmap, self.H, self.costmap.resolution_m
        successors = self.graph.successors
        start = np.asarray(start_xyyaw, dtype=np.float64).reshape(-1)
        goal = np.asarray(goal_xyyaw, dtype=np.float64).reshape(-1)
        self._check_pose("start", start)
        self._check_pose("goal", goal)
        sx, sy = (int(v) for v in cm.world_to_cell(start[0], start[1]))
        gx, gy = (int(v) for v in cm.world_to_cell(goal[0], goal[1]))
        sh, gh = self.primitives.heading_index(start[2]), self.primitives.heading_index(goal[2])
        goal_lat = self.state_pose(gx, gy, gh)
        ny = cm.shape[1]
        a = 1.0 - cfg.retrospective_penalty
        # a planner's costmap is fixed: replans towards the same goal cell reuse the Dijkstra
        if self._hobs is None or self._hobs[0] != (gx, gy):
            self._hobs = ((gx, gy), self._obstacle_heuristic(gx, gy))
        hobs = self._hobs[1]
        obstacle_at = hobs.at if self._core is not None else lambda ix, iy: hobs[ix * ny + iy]
        angles = self.primitives.heading_angles
        gxw, gyw = goal_lat[0], goal_lat[1]
        rad2 = cfg.distance_heuristic_radius_m**2
        dist = self._dist

        def heuristic(ix: int, iy: int, h: int) -> float:
            ho = obstacle_at(ix, iy)
            x, y = cm.origin_xy[0] + (ix + 0.5) * res, cm.origin_xy[1] + (iy + 0.5) * res
            d2 = (x - gxw) ** 2 + (y - gyw) ** 2
            if dist is not None and d2 <= rad2:
                hd = dist.distance((x, y, angles[h]), goal_lat)
            else:
                hd = math.sqrt(d2)
            return max(ho, a * hd / res)

        tol_cells2 = (cfg.goal_tolerance_m / res) ** 2
        tol_h = cfg.goal_heading_tolerance_bins

        def is_goal(ix: int, iy: int, h: int) -> bool:
            dh = abs(h - gh) % H
            return (ix - gx) ** 2 + (iy - gy) ** 2 <= tol_cells2 + 1e-9 and min(dh, H - dh) <= tol_h

        def sid(ix: int, iy: int, h: int) -> int:
            return (ix * ny + iy) * H + h

        s0 = sid(sx, sy, sh)
        h0 = heuristic(sx, sy, sh)
        if not math.isfinite(h0):
            return self._result(
                t0, "not_found", "no path: the 2-D obstacle heuristic finds the goal unreachable from the start", 0
            )
        if self._core is not None:
            return self._plan_compiled(t0, start, goal, hobs, (sx, sy, sh), h0, (gx, gy, gh), goal_lat, tol_cells2)
        g = {s0: 0.0}
        parent: dict[int, tuple[int, int, int]] = {}
        turn_of = {s0: 0}
        closed: set[int] = set()
        heap = [(h0, s0, sx, sy, sh)]
        iterations = 0
        countdown = 0
        while heap:
            f, s, ix, iy, h = heapq.heappop(heap)
            if s in closed:
                continue
            closed.add(s)
            iterations += 1
            gs = g[s]
            if is_goal(ix, iy, h):
                return self._finish(t0, start, s, None, gs, parent, iterations, "reached the goal lattice state")
            if iterations >= cfg.max_iterations:
                return self._result(t0, "not_found", f"iteration limit {cfg.max_iterations} reached", iterations)
            if (iterations & 127) == 0 and time.perf_counter() - t0 > cfg.max_planning_time_s:
                return self._result(
                    t0, "timed_out", f"planning time limit {cfg.max_planning_time_s:g} s reached", iterations
                )
            if cfg.use_analytic_expansion:
                countdown -= 1
                if countdown <= 0:
                    hnode = f - gs
                    countdown = int(max(cfg.analytic_expansion_ratio, hnode / cfg.analytic_expansion_ratio))
                    pose = self.state_pose(ix, iy, h)
                    if math.hypot(pose[0] - goal[0], pose[1] - goal[1]) <= cfg.analytic_expansion_max_length_m:
                        shot = self._analytic(pose, goal)
                        if shot is not None:
                            return self._finish(
                                t0,
                                start,
                                s,
                                shot[0],
                                gs + shot[1],
                                parent,
                                iterations,
                                "analytic expansion to the goal",
                            )
            for jx, jy, jh, c, turn, k in successors(ix, iy, h, turn_of[s]):
                j = (jx * ny + jy) * H + jh
                if j in closed:
                    continue
                gj = gs + c
                if gj < g.get(j, math.inf):
                    hj = heuristic(jx, jy, jh)
                    if hj == math.inf:
                        continue
                    g[j] = gj
                    parent[j] = (s, h, k)
                    turn_of[j] = turn
                    heapq.heappush(heap, (gj + hj, j, jx, jy, jh))
        return self._result(t0, "not_found", "search space exhausted: no path to the goal", iterations)

    def _obstacle_heuristic(self, gx: int, gy: int):  # type: ignore[no-untyped-def]
        """The obstacle heuristic towards goal cell (gx, gy): the compiled search's lazy Dijkstra
        (:class:`planning.compiled_search.LazyObstacleHeuristic`), or the reference's full array
        (flat, ``nx * ny``); zeros when ``use_obstacle_heuristic`` is off."""
        cfg, cm = self.config, self.costmap
        if self._core is not None:
            from planning.compiled_search import LazyObstacleHeuristic

            if not cfg.use_obstacle_heuristic:
                return LazyObstacleHeuristic.off()
            coarse, f = coarse_cost(cm.cost, self._blocked, cfg.downsample_obstacle_heuristic)
            return lazy_dijkstra(coarse, f, (gx, gy), cfg.cost_penalty, cfg.retrospective_penalty)
        if not cfg.use_obstacle_heuristic:
            return np.zeros(cm.shape[0] * cm.shape[1])
        return obstacle_heuristic(
            cm.cost,
            self._blocked,
            (gx, gy),
            cfg.cost_penalty,
            cfg.retrospective_penalty,
            cfg.downsample_obstacle_heuristic,
        ).reshape(-1)

    def _plan_compiled(
        self,
        t0: float,
        start: np.ndarray,
        goal: np.ndarray,
        hobs,  # type: ignore[no-untyped-def]
        s0: tuple[int, int, int],
        h0: float,
        g0: tuple[int, int, int],
        goal_lat: tuple[float, float, float],
        tol_cells2: float,
    ) -> PlanResult:
        """The search of :meth:`plan` in :class:`planning.compiled_search.CompiledSearch`."""
        from planning.lattice_core import GOAL, ITERATION_LIMIT

        cfg = self.config
        code, s, cost, tail, iterations, chain = self._core.run(  # type: ignore[union-attr]
            hobs,
            s0,
            h0,
            g0,
            goal_lat,
            (float(goal[0]), float(goal[1])),
            tol_cells2,
            cfg,
            lambda: time.perf_counter() - t0 > cfg.max_planning_time_s,
            lambda ix, iy, h: self._analytic(self.state_pose(ix, iy, h), goal),
        )
        if code == GOAL:
            reason = "reached the goal lattice state" if tail is None else "analytic expansion to the goal"
            return self._finish(t0, start, s, tail, cost, chain, iterations, reason)
        if code == ITERATION_LIMIT:
            return self._result(t0, "not_found", f"iteration limit {cfg.max_iterations} reached", iterations)
        if code == "time":
            return self._result(
                t0, "timed_out", f"planning time limit {cfg.max_planning_time_s:g} s reached", iterations
            )
        return self._result(t0, "not_found", "search space exhausted: no path to the goal", iterations)

    def _result(self, t0: float, status: str, reason: str, iterations: int) -> PlanResult:
        return PlanResult(status, reason, expansions=iterations, plan_ms=(time.perf_counter() - t0) * 1e3)

    def _finish(
        self,
        t0: float,
        start: np.ndarray,
        s: int,
        tail: np.ndarray | None,
        cost: float,
        parent: dict[int, tuple[int, int, int]],
        iterations: int,
        reason: str,
    ) -> PlanResult:
        H, ny = self.H, self.costmap.shape[1]
        chain = []
        while s in parent:
            ps, h, k = parent[s]
            chain.append((ps, h, k))
            s = ps
        cell, h0 = divmod(s, H)
        ix, iy = divmod(cell, ny)
        poses = [np.asarray(self.state_pose(ix, iy, h0))]
        for ps, h, k in reversed(chain):
            pc, _ = divmod(ps, H)
            px, py = divmod(pc, ny)
            x, y, _ = self.state_pose(px, py, h)
            rel = self._prims[h][k].poses
            poses.append(np.column_stack([x + rel[:, 0], y + rel[:, 1], rel[:, 2]]))
        if tail is not None:
            poses.append(tail)
        path = np.vstack(poses)
        if np.hypot(*(path[0, :2] - start[:2])) > 1e-9 or abs(path[0, 2] - start[2]) > 1e-9:
            path = np.vstack([start, path])
        path[:, 2] = wrap_angle(path[:, 2])
        return PlanResult(
            "found",
            reason,
            path,
            cost * self.costmap.resolution_m,
            path_length(path),
            iterations,
            (time.perf_counter() - t0) * 1e3,
        )
