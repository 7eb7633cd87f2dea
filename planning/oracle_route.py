"""Does the oracle planner find a bad-free route? (the generated-worlds benchmark's world check)

:func:`bad_free_route` plans from start to goal on the oracle costmap that the ``oracle``
trials use (:func:`planning.costmap.oracle_costmap`: tau 1 on favourable ground,
``unfavorable_tau`` elsewhere, walls lethal), with the lattice planner and motion primitives
of the trials' navigator, and measures the path's clearance: the smallest distance from any
point of it (resampled every 5 cm) to the centre of an unfavourable cell. A route counts as
bad-free when a path is found and its clearance is at least ``clearance_m`` (default 0.2 m:
the Go2's feet land about 0.19 m either side of its centre line, and the trials' costmap
inflates costs by 0.2 m for that reason, so this is the margin the oracle planner keeps). Only plain
arrays come in, so ``scripts`` can call it with any scenario's ground-truth rasters while
``envs`` (where scenarios are drawn) stays free of ``planning``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.costmap import CostmapConfig, oracle_costmap
from planning.evaluate import resample_path
from planning.lattice import LatticePlanner
from planning.navigator import NavigatorConfig
from planning.primitives import generate_primitives


@dataclass(frozen=True)
class RouteCheck:
    """Outcome of :func:`bad_free_route`: ``ok`` (found and clear), the plan's ``status``,
    ``length_m`` and ``clearance_m`` (inf when no unfavourable cell exists), and ``reason``
    (empty when ok)."""

    ok: bool
    status: str
    length_m: float
    clearance_m: float
    reason: str = ""


def path_clearance_m(poses: np.ndarray, favorable: np.ndarray, resolution_m: float) -> float:
    """Smallest distance (m) from the path to the centre of an unfavourable cell of ``favorable``
    (``(nx, ny)`` bool, origin (0, 0)); ``inf`` without unfavourable cells."""
    from scipy.spatial import cKDTree

    bad = np.argwhere(~np.asarray(favorable, dtype=bool))
    if len(bad) == 0 or len(poses) == 0:
        return float("inf")
    centres = (bad + 0.5) * resolution_m
    pts = resample_path(np.asarray(poses), 0.05)
    d, _ = cKDTree(centres).query(pts, k=1)
    return float(np.min(d))


def bad_free_route(
    favorable: np.ndarray,
    walls: np.ndarray,
    resolution_m: float,
    start,
    goal,
    unfavorable_tau: float = 0.2,
    costmap: CostmapConfig | None = None,
    navigator: NavigatorConfig | None = None,
    clearance_m: float = 0.2,
) -> RouteCheck:
    """Plan start -> goal as the oracle trials do and check the path keeps ``clearance_m`` from
    unfavourable ground. ``favorable`` and ``walls`` are ``(nx, ny)`` rasters at ``resolution_m``
    with origin (0, 0)."""
    nav = navigator or NavigatorConfig()
    cm = oracle_costmap(np.asarray(favorable, bool), np.asarray(walls, bool), resolution_m, unfavorable_tau, costmap)
    prims = generate_primitives(resolution_m, nav.turning_radius_m, nav.motion_model, nav.num_headings)
    try:
        result = LatticePlanner(cm, prims, nav.planner).plan(start, goal)
    except ValueError as exc:  # start or goal in collision / off the map
        return RouteCheck(False, "bad_pose", 0.0, 0.0, str(exc))
    if not result.found:
        return RouteCheck(False, result.status, 0.0, 0.0, f"oracle plan {result.status}: {result.reason}")
    clear = path_clearance_m(result.poses, favorable, resolution_m)
    ok = clear >= clearance_m
    why = "" if ok else f"oracle path passes {clear:.2f} m from unfavourable ground (< {clearance_m} m)"
    return RouteCheck(ok, result.status, float(result.length_m), clear, why)
