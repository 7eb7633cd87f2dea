"""Recoveries of the navigator, in the manner of Nav2's recovery behaviours (array-only).

Two things happen before a plan is attempted, at every replan:

* **relocation**: a start (or goal) whose footprint touches *learned*-lethal cells only (tau below
  ``lethal_tau``, :attr:`planning.costmap.Costmap.soft_lethal`; never walls) is planned from (to)
  the nearest pose whose footprint is free, at most ``relocate_max_m`` away
  (:func:`nearest_free_pose`); the straight segment between the two is prepended (appended) to
  the path, and the learned-lethal cells under its footprints become costs
  (:meth:`~planning.costmap.Costmap.soften`): learned scores are costs, never walls, under the
  robot's own footprint. Each relocation is counted (``start_relocated``, ``goal_relocated``).

When a plan fails and no valid path is left to follow, the behaviours of
:attr:`RecoveryConfig.behaviours` are run one after the other, each counted, with a replan after
each (as Nav2's ``RecoveryNode`` around its ``ComputePathToPose``):

* ``clear_around_robot`` (Nav2's ``ClearCostmapAroundRobot``): learned-lethal cells within
  ``clear_radius_m`` of the robot become costs for the replans that follow, until the robot has
  left that disc or ``clear_hold_s`` has passed (the map re-marks them at every frame, so a clear
  that lasted one replan would be undone before the robot moved);
* ``back_up`` (Nav2's ``BackUp``): drive backwards ``backup_dist_m`` at ``backup_speed_m_s``
  unless the footprint there touches a hard-lethal cell (then it is skipped, not counted);
* ``spin`` (Nav2's ``Spin``): turn in place by ``spin_rad`` towards the goal's bearing;
* ``clear_costmap`` (Nav2's ``ClearEntireCostmap`` of the global costmap, which its default
  behaviour tree clears beside the local one): every learned-lethal cell becomes a cost for
  ``clear_hold_s``, so a map whose learned walls close every route still yields the cheapest
  path (on an unseen world the three behaviours above alone looped: the map's lethal cells lay
  farther than ``clear_radius_m``, and each cycle backed the robot up again).

As in Nav2's ``RoundRobin`` recovery node, a successful plan does not reset the sequence: the
next failure runs the next behaviour, so a robot that fails again and again does not back up
every time. Once the sequence is exhausted it starts again at the next replan period (a trial
has a time limit; Nav2 would abort after ``number_of_retries``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from common.angles import wrap_angle
from common.config import ConfigMixin
from planning.costmap import Costmap


class RecoveryKind(str, Enum):
    """What the navigator did to recover (``.value`` is the JSON key of the counts)."""

    START_RELOCATED = "start_relocated"  #: planned from the nearest free pose
    GOAL_RELOCATED = "goal_relocated"  #: planned to the nearest free pose of the goal
    CLEAR_AROUND_ROBOT = "clear_around_robot"
    BACK_UP = "back_up"
    SPIN = "spin"
    CLEAR_COSTMAP = "clear_costmap"


BEHAVIOURS = (
    RecoveryKind.CLEAR_AROUND_ROBOT.value,
    RecoveryKind.BACK_UP.value,
    RecoveryKind.SPIN.value,
    RecoveryKind.CLEAR_COSTMAP.value,
)


@dataclass(frozen=True)
class RecoveryConfig(ConfigMixin):
    """Relocation of start and goal, and the recovery behaviours tried in order."""

    relocate: bool = True  #: plan from / to the nearest free pose of a learned-lethal start / goal
    relocate_max_m: float = 2.0  #: the farthest a start or goal is moved
    behaviours: tuple[str, ...] = BEHAVIOURS  #: tried in this order; () disables them
    clear_radius_m: float = 1.5  #: Nav2's ``reset_distance`` is a square of this half-size
    clear_hold_s: float = 10.0
    backup_dist_m: float = 0.3
    backup_speed_m_s: float = 0.15
    spin_rad: float = math.pi / 2  #: Nav2's default ``spin_dist``
    spin_speed_rad_s: float = 0.6
    #: a back-up or spin that has not covered its distance by this multiple of its nominal time ends
    timeout_factor: float = 3.0

    def __post_init__(self) -> None:
        from common.checks import check_positive

        for key in (
            "relocate_max_m",
            "clear_radius_m",
            "clear_hold_s",
            "backup_dist_m",
            "backup_speed_m_s",
            "spin_rad",
            "spin_speed_rad_s",
        ):
            check_positive("RecoveryConfig", key, getattr(self, key))
        if not self.timeout_factor >= 1:
            raise ValueError(f"RecoveryConfig.timeout_factor must be >= 1, got {self.timeout_factor}")
        for b in self.behaviours:
            if b not in BEHAVIOURS:
                raise ValueError(f"RecoveryConfig.behaviours: {b!r} is not one of {list(BEHAVIOURS)}")


def segment(a, b, spacing_m: float) -> np.ndarray:
    """Poses (N, 3) from ``a`` to ``b`` along a straight line at most ``spacing_m`` apart, heading along it
    (``a``'s and ``b``'s own headings at the ends)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = math.hypot(*(b[:2] - a[:2]))
    n = max(2, int(math.ceil(d / spacing_m)) + 1)
    s = np.linspace(0.0, 1.0, n)[:, None]
    out = np.hstack([a[None, :2] + s * (b[:2] - a[:2]), np.full((n, 1), math.atan2(*(b[1::-1] - a[1::-1])))])
    out[0, 2], out[-1, 2] = a[2], b[2]
    return out


def nearest_free_pose(
    costmap: Costmap, pose, max_dist_m: float, heading_angles, toward=None, max_candidates: int = 400
) -> np.ndarray | None:
    """The nearest lattice pose (a cell centre, one of ``heading_angles``) whose footprint is free,
    reached from ``pose`` along a straight segment whose footprints touch no hard-lethal cell;
    None if there is none within ``max_dist_m``.

    Cells where the footprint is free at every heading (the robot can turn there) come first; a
    pose boxed in at one heading may have no way out. The heading is the free one nearest the
    bearing to ``toward`` (an x, y; default: ``pose``'s own heading)."""
    pose = np.asarray(pose, dtype=float).reshape(3)
    res = costmap.resolution_m
    angles = np.asarray(heading_angles, dtype=float)
    stack = costmap.footprint_lethal_stack(0)
    free = ~stack[costmap.footprint_bin(angles)]  # (H, nx, ny)
    ix0, iy0 = (int(v) for v in costmap.world_to_cell(pose[0], pose[1]))
    r = int(math.ceil(max_dist_m / res))
    nx, ny = costmap.shape
    x0, x1, y0, y1 = max(0, ix0 - r), min(nx, ix0 + r + 1), max(0, iy0 - r), min(ny, iy0 + r + 1)
    if x0 >= x1 or y0 >= y1:
        return None
    window = free[:, x0:x1, y0:y1]
    hard = costmap.hard_lethal
    for usable in (window.all(axis=0), window.any(axis=0)):
        cx, cy = np.nonzero(usable)
        px, py = costmap.cell_center(cx + x0, cy + y0)
        dist = np.hypot(px - pose[0], py - pose[1])
        order = [k for k in np.argsort(dist, kind="stable")[:max_candidates] if dist[k] <= max_dist_m]
        for k in order:
            want = pose[2] if toward is None else math.atan2(toward[1] - py[k], toward[0] - px[k])
            ok = np.nonzero(window[:, cx[k], cy[k]])[0]
            h = ok[int(np.argmin(np.abs(wrap_angle(angles[ok] - want))))]
            target = np.array([px[k], py[k], angles[h]])
            if not (costmap.footprint_mask(segment(pose, target, res / 2)) & hard).any():
                return target
    return None


class Recoveries:
    """The behaviour sequence: which one runs, its velocity commands, and the counts."""

    def __init__(self, config: RecoveryConfig) -> None:
        self.config = config
        self.counts: dict[str, int] = {}
        self._next = 0
        self._active: tuple[str, float, np.ndarray] | None = None  # (kind, start t, start pose)
        self._clear: tuple[np.ndarray | None, float] | None = None  # (centre xy or None = all, until t)

    def count(self, kind: RecoveryKind | str) -> None:
        key = RecoveryKind(kind).value
        self.counts[key] = self.counts.get(key, 0) + 1

    @property
    def running(self) -> bool:
        """Whether a back-up or spin is under way (the navigator then sends its commands)."""
        return self._active is not None

    @property
    def exhausted(self) -> bool:
        return self._next >= len(self.config.behaviours)

    def clear_region(self, costmap: Costmap, t: float, pose) -> np.ndarray | None:
        """The cleared region (bool mask: a disc, or the whole map) while it holds at ``t`` and ``pose``, else None."""
        if self._clear is None:
            return None
        centre, until = self._clear
        away = centre is not None and math.hypot(*(np.asarray(pose)[:2] - centre)) > self.config.clear_radius_m
        if t > until or away:
            self._clear = None
            return None
        if centre is None:
            return np.ones(costmap.shape, dtype=bool)
        return costmap.disc_mask(centre[0], centre[1], self.config.clear_radius_m)

    def start_next(self, t: float, pose, costmap: Costmap | None, goal) -> bool:
        """Start the next behaviour of the sequence; False when it is exhausted (then it restarts)."""
        cfg = self.config
        pose = np.asarray(pose, dtype=float)
        while not self.exhausted:
            kind = cfg.behaviours[self._next]
            self._next += 1
            if kind == RecoveryKind.CLEAR_AROUND_ROBOT.value:
                self._clear = (pose[:2].copy(), t + cfg.clear_hold_s)
            elif kind == RecoveryKind.CLEAR_COSTMAP.value:
                self._clear = (None, t + cfg.clear_hold_s)
            elif kind == RecoveryKind.BACK_UP.value:
                c, s = math.cos(pose[2]), math.sin(pose[2])
                back = pose - np.array([c, s, 0.0]) * cfg.backup_dist_m
                if costmap is not None and (
                    not bool(costmap.in_bounds(back[0], back[1]))
                    or (
                        costmap.footprint_mask(segment(pose, back, costmap.resolution_m / 2)) & costmap.hard_lethal
                    ).any()
                ):
                    continue  # backing up would hit a wall: skipped, not counted
                self._active = (kind, t, pose.copy())
            else:
                bearing = math.atan2(goal[1] - pose[1], goal[0] - pose[0])
                self._active = (kind, t, np.array([*pose[:2], math.copysign(1.0, wrap_angle(bearing - pose[2]))]))
            self.count(kind)
            return True
        self._next = 0
        return False

    def command(self, t: float, pose) -> tuple[float, float, float] | None:
        """The running behaviour's command at ``t``, or None once it has finished."""
        if self._active is None:
            return None
        cfg = self.config
        kind, t0, start = self._active
        pose = np.asarray(pose, dtype=float)
        if kind == RecoveryKind.BACK_UP.value:
            done = math.hypot(*(pose[:2] - start[:2])) >= cfg.backup_dist_m
            limit = cfg.backup_dist_m / cfg.backup_speed_m_s
            cmd = (-cfg.backup_speed_m_s, 0.0, 0.0)
        else:  # spin: by time at the commanded rate (yaw is not accumulated across the wrap)
            limit = cfg.spin_rad / cfg.spin_speed_rad_s
            done = t - t0 >= limit
            cmd = (0.0, 0.0, float(start[2]) * cfg.spin_speed_rad_s)
        if done or t - t0 >= cfg.timeout_factor * limit:
            self._active = None
            return None
        return cmd
