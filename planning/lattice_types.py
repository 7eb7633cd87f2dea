"""The state-lattice search's settings and outcome (Nav2 SMAC State Lattice's parameters).

:class:`LatticeConfig` holds the search settings, with SMAC State Lattice's defaults (its
penalties, analytic expansion and heuristic options; see :mod:`planning.lattice` for how they
enter the traversal cost); :class:`PlanResult` is the outcome of one planning request and
:func:`path_length` the planar length of its poses. :mod:`planning.lattice` re-exports all three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from common.config import ConfigMixin


@dataclass(frozen=True)
class LatticeConfig(ConfigMixin):
    """Search settings; the defaults are SMAC State Lattice's (except where noted)."""

    goal_tolerance_m: float = 0.25
    goal_heading_tolerance_bins: int = 0
    max_iterations: int = 1_000_000
    max_planning_time_s: float = 5.0
    change_penalty: float = 0.05
    non_straight_penalty: float = 1.05
    cost_penalty: float = 2.0
    retrospective_penalty: float = 0.015
    rotation_penalty: float = 5.0
    use_analytic_expansion: bool = True
    analytic_expansion_ratio: float = 3.5
    analytic_expansion_max_length_m: float = 3.0
    analytic_expansion_max_cost: float = 200.0 / 252.0  #: normalised (SMAC: 200 of 252)
    use_obstacle_heuristic: bool = True
    #: SMAC downsamples by 2 by default; here the full-resolution grid is the default because
    #: its tighter estimate saves more Python expansions than the Dijkstra costs (paper_sim,
    #: 15 m: 533 vs 3913 expansions, 27 vs 73 ms)
    downsample_obstacle_heuristic: bool = False
    distance_heuristic: str = "auto"  #: auto (Dubins; SE2 for omni), dubins, reeds_shepp, se2, none
    distance_heuristic_radius_m: float = 10.0  #: beyond it the Euclidean lower bound is used
    sample_spacing_cells: float = 0.5  #: primitives are densified to this spacing for checks
    #: run the search in the compiled core (:mod:`planning.lattice_core`, same costs and order);
    #: False runs the pure-Python loop of :meth:`planning.lattice.LatticePlanner.plan`, the
    #: reference (Reeds-Shepp always uses it)
    compiled_search: bool = True

    def __post_init__(self) -> None:
        for name in (
            "goal_tolerance_m",
            "change_penalty",
            "cost_penalty",
            "retrospective_penalty",
            "rotation_penalty",
            "analytic_expansion_max_length_m",
            "distance_heuristic_radius_m",
        ):
            if not getattr(self, name) >= 0:
                raise ValueError(f"LatticeConfig.{name} must be >= 0, got {getattr(self, name)}")
        if not self.analytic_expansion_ratio > 0:
            raise ValueError(f"LatticeConfig.analytic_expansion_ratio must be > 0, got {self.analytic_expansion_ratio}")
        if not self.analytic_expansion_max_cost >= 0:
            raise ValueError(
                f"LatticeConfig.analytic_expansion_max_cost must be >= 0, got {self.analytic_expansion_max_cost}"
            )
        if not self.non_straight_penalty >= 1.0:
            raise ValueError(f"LatticeConfig.non_straight_penalty must be >= 1, got {self.non_straight_penalty}")
        if not 0 <= self.retrospective_penalty < 1:
            raise ValueError("LatticeConfig.retrospective_penalty must lie in [0, 1)")
        tol = self.goal_heading_tolerance_bins
        if int(tol) != tol or tol < 0:
            raise ValueError("LatticeConfig.goal_heading_tolerance_bins must be a non-negative integer")
        if self.max_iterations < 1 or not self.max_planning_time_s > 0:
            raise ValueError("LatticeConfig.max_iterations and max_planning_time_s must be positive")
        if self.distance_heuristic not in ("auto", "dubins", "reeds_shepp", "se2", "none"):
            raise ValueError(
                f"LatticeConfig.distance_heuristic {self.distance_heuristic!r} is not one of "
                "auto, dubins, reeds_shepp, se2, none"
            )
        if not 0 < self.sample_spacing_cells <= 1:
            raise ValueError("LatticeConfig.sample_spacing_cells must lie in (0, 1]")


@dataclass(frozen=True)
class PlanResult:
    """Outcome of one planning request."""

    status: str  #: "found", "not_found" or "timed_out"
    reason: str
    poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  #: (N, 3) x, y, yaw
    cost: float = math.inf  #: search cost in metres (cells x resolution)
    length_m: float = 0.0
    expansions: int = 0
    plan_ms: float = 0.0

    @property
    def found(self) -> bool:
        """True when a path was found."""
        return self.status == "found"


def path_length(poses: np.ndarray) -> float:
    """Planar length of a pose sequence."""
    p = np.asarray(poses)
    return float(np.sum(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1])))) if len(p) > 1 else 0.0
