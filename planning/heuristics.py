"""Heuristics for the lattice search: a cost-aware 2-D Dijkstra from the goal and OMPL curve distances.

Both return costs in SMAC's unit, cells of travel: a move of ``L`` cells over normalised
cost ``n`` costs ``L ((1 - retrospective_penalty) + cost_penalty n)``. The obstacle heuristic
(as SMAC's) runs an 8-connected Dijkstra from the goal on an optionally 2x-downsampled grid
(a coarse cell takes the cheapest of its fine cells and is blocked only when all of them
are), with step cost ``step ((1 - retro) + cost_penalty mean(n_u, n_v))``; cells where the
footprint is lethal at every heading are blocked. It is a good estimate, not a proven lower
bound. The distance heuristic is the length of the shortest Dubins (forward only) or
Reeds-Shepp curve, or the Euclidean distance (SE2, for omnidirectional bases), times
``1 - retro``: a lower bound for primitives whose turns respect the turning radius. The
``diff`` set's rotations in place do not (each costs ``rotation_penalty``, less than a
Dubins loop), so there the Dubins term, which ``distance_heuristic: auto`` picks for every
model but ``omni`` (as SMAC uses Dubins for a lattice without reversing), can overestimate: a
turn on the spot may then come out dearer than the search's optimum. With the analytic
expansion on (the default), the search usually ends in a Dubins shot either way.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from common.angles import wrap_angle

DISTANCE_MODELS = ("dubins", "reeds_shepp", "se2")


def coarse_cost(cost: np.ndarray, blocked: np.ndarray, downsample: bool = True) -> tuple[np.ndarray, int]:
    """The obstacle heuristic's grid: ``(coarse cost (cx, cy), factor f)``.

    A coarse cell takes the cheapest of its ``f x f`` fine cells and is ``inf`` (blocked) only
    when all of them are blocked; the fine grid is padded with blocked cells to a multiple of ``f``.
    """
    nx, ny = cost.shape
    f = 2 if downsample else 1
    cx, cy = -(-nx // f), -(-ny // f)
    c = np.full((cx * f, cy * f), np.inf)
    c[:nx, :ny] = np.where(blocked, np.inf, cost)
    return c.reshape(cx, f, cy, f).min(axis=(1, 3)), f


def lazy_dijkstra(
    coarse: np.ndarray, f: int, goal_cell: tuple[int, int], cost_penalty: float, retrospective_penalty: float
):  # type: ignore[no-untyped-def]
    """:func:`obstacle_heuristic`'s Dijkstra on :func:`coarse_cost`'s grid ``(coarse, f)`` towards the
    goal's fine cell, as the compiled search's :class:`planning.compiled_search.LazyObstacleHeuristic`
    (settled only as far as it is asked)."""
    from planning.compiled_search import LazyObstacleHeuristic

    goal = (goal_cell[0] // f, goal_cell[1] // f)
    return LazyObstacleHeuristic(coarse, goal, 1.0 - retrospective_penalty, cost_penalty, f)


def obstacle_heuristic(
    cost: np.ndarray,
    blocked: np.ndarray,
    goal_cell: tuple[int, int],
    cost_penalty: float,
    retrospective_penalty: float,
    downsample: bool = True,
    compiled: bool = False,
) -> np.ndarray:
    """Cost-to-goal per fine cell, ``(nx, ny)``, ``inf`` where the goal cannot be reached.

    ``compiled`` runs the same Dijkstra in :class:`planning.compiled_search.LazyObstacleHeuristic`
    to the end (equal distances, no sparse graph to build); False uses scipy, the reference.
    The compiled planner settles that Dijkstra only as far as its search asks.
    """
    nx, ny = cost.shape
    coarse, f = coarse_cost(cost, blocked, downsample)
    if compiled:
        lazy = lazy_dijkstra(coarse, f, goal_cell, cost_penalty, retrospective_penalty)
        return np.repeat(np.repeat(lazy.settle_all(), f, axis=0), f, axis=1)[:nx, :ny]
    cx, cy = coarse.shape
    a = 1.0 - retrospective_penalty
    ok = np.isfinite(coarse)
    ids = np.arange(cx * cy).reshape(cx, cy)
    rows, cols, w = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        xs = slice(0, cx - dx)
        ys = slice(max(0, -dy), cy - max(0, dy))
        xd = slice(dx, cx)
        yd = slice(max(0, dy), cy + min(0, dy))
        both = ok[xs, ys] & ok[xd, yd]
        step = f * math.hypot(dx, dy)
        rows.append(ids[xs, ys][both])
        cols.append(ids[xd, yd][both])
        w.append(step * (a + cost_penalty * 0.5 * (coarse[xs, ys][both] + coarse[xd, yd][both])))
    r, k, wt = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    graph = coo_matrix((wt + 1e-12, (r, k)), shape=(cx * cy, cx * cy)).tocsr()
    gx, gy = goal_cell[0] // f, goal_cell[1] // f
    dist = dijkstra(graph, directed=False, indices=int(ids[gx, gy]))
    dist = dist.reshape(cx, cy)
    fine = np.repeat(np.repeat(dist, f, axis=0), f, axis=1)[:nx, :ny]
    return fine


class DistanceHeuristic:
    """Shortest-curve distance (metres) between planar poses through OMPL's state spaces."""

    def __init__(self, model: str, turning_radius_m: float) -> None:
        if model not in DISTANCE_MODELS:
            raise ValueError(f"distance model must be one of {DISTANCE_MODELS}, got {model!r}")
        from ompl import base as ob

        self.model = model
        self.turning_radius_m = float(turning_radius_m)
        if model == "dubins":
            self.space = ob.DubinsStateSpace(self.turning_radius_m, False)
        elif model == "reeds_shepp":
            self.space = ob.ReedsSheppStateSpace(self.turning_radius_m)
        else:
            self.space = ob.SE2StateSpace()
        self._a = self.space.allocState()
        self._b = self.space.allocState()
        self._c = self.space.allocState()

    def _set(self, s, pose) -> None:  # type: ignore[no-untyped-def]
        s.setX(float(pose[0]))
        s.setY(float(pose[1]))
        s.setYaw(float(pose[2]))

    def distance(self, a, b) -> float:  # type: ignore[no-untyped-def]
        """Curve length from pose ``a`` to pose ``b`` (x, y, yaw); Euclidean for SE2."""
        if self.model == "se2":
            return math.hypot(b[0] - a[0], b[1] - a[1])
        self._set(self._a, a)
        self._set(self._b, b)
        return float(self.space.distance(self._a, self._b))

    def interpolate(self, a, b, spacing_m: float) -> np.ndarray:  # type: ignore[no-untyped-def]
        """Poses along the shortest curve from ``a`` to ``b`` every ~``spacing_m``, ending at ``b``."""
        length = self.distance(a, b)
        n = max(1, int(math.ceil(length / spacing_m)))
        out = np.empty((n, 3))
        if self.model == "se2":
            t = np.arange(1, n + 1) / n
            dyaw = wrap_angle(b[2] - a[2])
            out[:, 0] = a[0] + t * (b[0] - a[0])
            out[:, 1] = a[1] + t * (b[1] - a[1])
            out[:, 2] = a[2] + t * dyaw
            return out
        self._set(self._a, a)
        self._set(self._b, b)
        for i in range(n):
            self.space.interpolate(self._a, self._b, (i + 1) / n, self._c)
            out[i] = (self._c.getX(), self._c.getY(), self._c.getYaw())
        return out
