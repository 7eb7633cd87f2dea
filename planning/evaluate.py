"""Planner-independent path measures: cost integral over a costmap, and exposure to bad ground.

Used to compare the lattice planner with the sampling baselines on equal terms: every
path is resampled to half a cell and charged ``∫ ((1 - retrospective_penalty) +
cost_penalty n(s)) ds`` in metres (SMAC's raw traversal cost without the turn penalties).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from planning.costmap import Costmap


def resample_path(poses: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points along the polyline through ``poses`` (x, y columns) at most ``spacing_m`` apart."""
    p = np.asarray(poses, dtype=np.float64)[:, :2]
    if len(p) < 2:
        return p.copy()
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.r_[0.0, np.cumsum(seg)]
    n = max(2, int(np.ceil(s[-1] / spacing_m)) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, p[:, 0]), np.interp(t, s, p[:, 1])])


def path_cost_integral(
    costmap: Costmap, poses: np.ndarray, cost_penalty: float = 2.0, retrospective_penalty: float = 0.015
) -> float:
    """``∫ (1 - retro + cost_penalty n) ds`` along the path in metres; ``inf`` if it crosses lethal cells."""
    pts = resample_path(poses, costmap.resolution_m / 2)
    if len(pts) < 2:
        return 0.0
    mid = 0.5 * (pts[1:] + pts[:-1])
    n = costmap.cost_at(mid[:, 0], mid[:, 1])
    ds = np.hypot(*np.diff(pts, axis=0).T)
    return float(np.sum(ds * ((1.0 - retrospective_penalty) + cost_penalty * n)))


def bad_fraction(
    poses: np.ndarray, favorable_at: Callable[[np.ndarray, np.ndarray], np.ndarray], spacing_m: float = 0.05
) -> float:
    """Share of the path's length over unfavourable ground (``favorable_at(x, y)`` is vectorised)."""
    pts = resample_path(poses, spacing_m)
    if len(pts) < 2:
        return 0.0
    mid = 0.5 * (pts[1:] + pts[:-1])
    ds = np.hypot(*np.diff(pts, axis=0).T)
    total = float(ds.sum())
    if total <= 0:
        return 0.0
    bad = ~np.asarray(favorable_at(mid[:, 0], mid[:, 1]), dtype=bool)
    return float(ds[bad].sum() / total)
