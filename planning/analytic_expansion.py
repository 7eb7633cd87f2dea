"""Analytic expansion of the lattice search (SMAC's ``analytic_expansion.cpp``).

Now and then the search tries to reach the exact goal pose with one OMPL curve (Dubins or
SE2, :class:`planning.heuristics.DistanceHeuristic`); the curve is taken if it is short
enough, its footprint touches no lethal cell and no cell under it costs more than
``analytic_expansion_max_cost``. Its cost is SMAC's traversal cost along the curve, times
``non_straight_penalty`` when its end headings differ (a curve between equal headings, an
S-curve included, is charged as straight: the rule looks at the ends, not along the curve).
"""

from __future__ import annotations

import numpy as np

from common.angles import wrap_angle
from planning.costmap import Costmap


def analytic_expansion(
    curve, costmap: Costmap, cfg, pose: tuple[float, float, float], goal: np.ndarray
) -> tuple[np.ndarray, float] | None:
    """A curve from ``pose`` to the exact goal pose, or None when it is too long, touches a lethal
    cell or crosses a cell costlier than ``analytic_expansion_max_cost``; returns (poses, cost in cells)."""
    cm = costmap
    length = curve.distance(pose, goal)
    if length > cfg.analytic_expansion_max_length_m:
        return None
    pts = curve.interpolate(pose, goal, cfg.sample_spacing_cells * cm.resolution_m)
    if np.any(cm.pose_lethal(pts[:, 0], pts[:, 1], pts[:, 2])):
        return None
    n = cm.cost_at(pts[:, 0], pts[:, 1])
    if np.any(n > cfg.analytic_expansion_max_cost):
        return None
    seg = np.hypot(np.diff(np.r_[pose[0], pts[:, 0]]), np.diff(np.r_[pose[1], pts[:, 1]])) / cm.resolution_m
    cost = float(np.sum(seg * ((1 - cfg.retrospective_penalty) + cfg.cost_penalty * n)))
    curved = abs(wrap_angle(goal[2] - pose[2])) > 1e-6
    return pts, cost * (cfg.non_straight_penalty if curved else 1.0)
