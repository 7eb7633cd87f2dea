"""Motion primitives for the state lattice: loaded from Nav2 lattice JSON files or generated.

Nav2 SMAC State Lattice files (``nav2_smac_planner/lattice_primitives``) come in two
format versions, both read here:

* version 1.0: each primitive has ``start_angle`` / ``end_angle`` in radians and its
  ``poses`` start with the start pose ``[0, 0, yaw0]``;
* the newer format: ``start_angle_index`` / ``end_angle_index`` into
  ``lattice_metadata.heading_angles`` and ``left_turn``; ``poses`` omit the start pose.

In both, poses are ``[x, y, yaw]`` with x, y relative to the primitive's start and yaw the
absolute heading, and ``lattice_metadata`` gives ``grid_resolution``, ``turning_radius``,
``motion_model`` and ``heading_angles``. The generator below is the project's own: for
each start heading it joins the start to the nearest grid point reached by an arc of
radius >= the turning radius plus a straight segment, adds straight moves along the
heading's lattice vector, in-place rotations (``diff``) and sideways moves (``omni``).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass

import numpy as np

from common.angles import wrap_angle

MOTION_MODELS = ("ackermann", "diff", "omni")
_TWO_PI = 2.0 * math.pi
#: the largest turning radius the generator takes, in grid cells: its search window spans four
#: radii each way, and its time and memory grow with the window's area (200 cells: about 4 s)
MAX_TURNING_RADIUS_CELLS = 200


@dataclass(frozen=True)
class Primitive:
    """One motion from a lattice state at heading ``start_heading`` (poses relative to its start)."""

    start_heading: int
    end_heading: int
    poses: np.ndarray  #: (K, 3) [dx, dy, yaw] after the start, the last one the end pose
    length_m: float  #: planar path length (0 for a rotation in place)
    kind: str  #: "straight", "turn", "rotate" or "lateral"
    turn: int  #: +1 left, -1 right, 0 none
    end_cell: tuple[int, int]  #: end offset in cells


@dataclass(frozen=True)
class MotionPrimitives:
    """A primitive set for one grid resolution and set of headings."""

    resolution_m: float
    heading_angles: tuple[float, ...]
    motion_model: str
    turning_radius_m: float
    primitives: tuple[Primitive, ...]
    source: str = "generated"

    @property
    def num_headings(self) -> int:
        """Number of heading bins."""
        return len(self.heading_angles)

    def for_heading(self, heading: int) -> list[Primitive]:
        """The primitives that start at heading index ``heading``."""
        return [p for p in self.primitives if p.start_heading == heading]

    def heading_index(self, yaw: float) -> int:
        """Index of the lattice heading nearest to ``yaw``."""
        d = [abs(wrap_angle(yaw - a)) for a in self.heading_angles]
        return int(np.argmin(d))

    def check_resolution(self, resolution_m: float) -> None:
        """Raise ``ValueError`` unless the primitives were made for ``resolution_m``."""
        if abs(resolution_m - self.resolution_m) > 1e-6 * max(1.0, resolution_m):
            raise ValueError(
                f"motion primitives from {self.source} are for a {self.resolution_m:g} m grid, but the "
                f"costmap's resolution is {resolution_m:g} m; use a primitive file generated for "
                f"{resolution_m:g} m or generate_primitives(resolution_m={resolution_m:g}, ...)"
            )


# ---------------------------------------------------------------------------- loading
def _classify(
    poses: np.ndarray, start: int, end: int, heading_angles: tuple[float, ...], left_turn: bool | None
) -> tuple[str, int]:
    xy = float(np.hypot(poses[-1, 0], poses[-1, 1]))
    if start != end:
        if left_turn is None:
            # a half turn (+pi) wraps to -pi, a right turn; Nav2 files name left_turn, generated
            # sets never turn by pi
            left_turn = wrap_angle(heading_angles[end] - heading_angles[start]) > 0
        turn = 1 if left_turn else -1
        return ("rotate" if xy < 1e-6 else "turn"), turn
    direction = math.atan2(poses[-1, 1], poses[-1, 0])
    if xy > 1e-9 and abs(wrap_angle(direction - heading_angles[start])) > math.pi / 4:
        return "lateral", 0
    return "straight", 0


def _make_primitive(
    poses: np.ndarray,
    start: int,
    end: int,
    heading_angles: tuple[float, ...],
    resolution_m: float,
    left_turn: bool | None,
    where: str,
) -> Primitive:
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] != 3 or len(poses) == 0:
        raise ValueError(f"{where}: poses must be a list of [x, y, yaw], got shape {poses.shape}")
    cells = poses[-1, :2] / resolution_m
    end_cell = np.round(cells)
    if np.max(np.abs(cells - end_cell)) > 0.05:
        raise ValueError(f"{where}: end pose {poses[-1, :2].tolist()} does not lie on the {resolution_m:g} m grid")
    xy = np.vstack([[0.0, 0.0], poses[:, :2]])
    length = float(np.sum(np.hypot(np.diff(xy[:, 0]), np.diff(xy[:, 1]))))
    kind, turn = _classify(poses, start, end, heading_angles, left_turn)
    return Primitive(start, end, poses, length, kind, turn, (int(end_cell[0]), int(end_cell[1])))


def load_nav2_primitives(path: str | os.PathLike) -> MotionPrimitives:
    """Read a Nav2 SMAC lattice primitive JSON file (format 1.0 or the newer one)."""
    where = os.fspath(path)
    with open(path, "r", encoding="utf-8") as fh:
        data = json.load(fh)
    try:
        meta = data["lattice_metadata"]
        raw = data["primitives"]
        resolution = float(meta["grid_resolution"])
        radius = float(meta["turning_radius"])
        model = str(meta["motion_model"])
        angles = tuple(float(a) for a in meta["heading_angles"])
    except (KeyError, TypeError) as exc:
        raise ValueError(f"{where}: not a Nav2 lattice file (missing {exc})") from None
    if model not in MOTION_MODELS:
        raise ValueError(f"{where}: motion_model {model!r} is not one of {MOTION_MODELS}")
    n = len(angles)
    prims = []
    for k, p in enumerate(raw):
        loc = f"{where}: primitive {k}"
        if "start_angle_index" in p:
            start, end = int(p["start_angle_index"]), int(p["end_angle_index"])
            poses = np.asarray(p["poses"], dtype=np.float64)
            left = bool(p["left_turn"]) if "left_turn" in p else None
        elif "start_angle" in p:

            def index(a: float) -> int:
                d = [abs(wrap_angle(a - b)) for b in angles]
                i = int(np.argmin(d))
                if d[i] > 1e-3:
                    raise ValueError(f"{loc}: angle {a} is not one of the file's heading_angles")
                return i

            start, end = index(float(p["start_angle"])), index(float(p["end_angle"]))
            poses = np.asarray(p["poses"], dtype=np.float64)
            if len(poses) > 1 and np.hypot(poses[0, 0], poses[0, 1]) < 1e-3 * resolution:
                poses = poses[1:]  # format 1.0 lists the start pose first
            left = None
        else:
            raise ValueError(f"{loc}: neither start_angle_index nor start_angle is given")
        if not (0 <= start < n and 0 <= end < n):
            raise ValueError(f"{loc}: heading index out of range 0..{n - 1}")
        prims.append(_make_primitive(poses, start, end, angles, resolution, left, loc))
    missing = sorted(set(range(n)) - {p.start_heading for p in prims})
    if missing:
        raise ValueError(f"{where}: no primitives start at heading(s) {missing}")
    return MotionPrimitives(resolution, angles, model, radius, tuple(prims), source=where)


# ---------------------------------------------------------------------------- generation
#: the grid-aligned heading counts of generated primitives -> each quarter's smallest grid vectors
_QUARTER_VECTORS = {4: [(1, 0)], 8: [(1, 0), (1, 1)], 16: [(1, 0), (2, 1), (1, 1), (1, 2)]}
HEADING_COUNTS = tuple(_QUARTER_VECTORS)


def lattice_vectors(num_headings: int) -> list[tuple[int, int]]:
    """Smallest grid vectors of the headings (4, 8 or 16 headings, counter-clockwise from +x)."""
    base = _QUARTER_VECTORS
    if num_headings not in base:
        raise ValueError(f"num_headings must be 4, 8 or 16 (grid-aligned headings), got {num_headings}")
    out = []
    for quarter in range(4):
        for x, y in base[num_headings]:
            for _ in range(quarter):
                x, y = -y, x
            out.append((x, y))
    return out


def _turn_poses(t1: float, t2: float, r: float, a0: float, delta: float, spacing: float) -> np.ndarray:
    """Poses of straight(t1 - t2 if t1 > t2) + arc(r, delta) + straight(t2 - t1 if t2 > t1)."""
    s_before, s_after = max(t1 - t2, 0.0), max(t2 - t1, 0.0)
    arc = r * abs(delta)
    total = s_before + arc + s_after
    k = max(2, int(math.ceil(total / spacing)))
    s = np.linspace(0.0, total, k + 1)[1:]
    sign = 1.0 if delta > 0 else -1.0
    out = np.empty((len(s), 3))
    c0, s0 = math.cos(a0), math.sin(a0)
    for i, si in enumerate(s):
        if si <= s_before:
            out[i] = (si * c0, si * s0, a0)
            continue
        sa = min(si - s_before, arc)
        phi = sa / r
        lx, ly = r * math.sin(phi), sign * r * (1 - math.cos(phi))  # in the start frame
        x = s_before * c0 + c0 * lx - s0 * ly
        y = s_before * s0 + s0 * lx + c0 * ly
        yaw = a0 + sign * phi
        rest = si - s_before - sa
        out[i] = (x + rest * math.cos(yaw), y + rest * math.sin(yaw), yaw)
    return out


def check_turning_radius(turning_radius_m: float, resolution_m: float) -> None:
    """Raise ValueError when the generator cannot take ``turning_radius_m`` on a grid of
    ``resolution_m`` (more than :data:`MAX_TURNING_RADIUS_CELLS` cells)."""
    if turning_radius_m / resolution_m > MAX_TURNING_RADIUS_CELLS:
        raise ValueError(
            f"turning radius {turning_radius_m:g} m is {turning_radius_m / resolution_m:.0f} cells of "
            f"{resolution_m:g} m; the generator takes at most {MAX_TURNING_RADIUS_CELLS} (its search window, "
            "four radii each way, grows with their square)"
        )


def generate_primitives(
    resolution_m: float,
    turning_radius_m: float = 0.5,
    motion_model: str = "diff",
    num_headings: int = 16,
    straight_cells: int = 2,
    max_heading_change: int | None = None,
) -> MotionPrimitives:
    """Generate a primitive set for a grid resolution, turning radius and motion model.

    ``straight_cells``: a straight move repeats the heading's lattice vector until it spans
    at least this many cells. ``max_heading_change``: turns reach headings up to this many
    bins away (default 2 for 16 headings, 1 otherwise).
    """
    if motion_model not in MOTION_MODELS:
        raise ValueError(f"motion_model must be one of {MOTION_MODELS}, got {motion_model!r}")
    if not resolution_m > 0 or not turning_radius_m > 0:
        raise ValueError(
            f"resolution_m and turning_radius_m must be positive, got {resolution_m} and {turning_radius_m}"
        )
    check_turning_radius(turning_radius_m, resolution_m)
    vecs = lattice_vectors(num_headings)
    angles = tuple(math.atan2(y, x) % _TWO_PI for x, y in vecs)
    dmax = max_heading_change if max_heading_change is not None else (2 if num_headings == 16 else 1)
    spacing = resolution_m / 2
    window = int(math.ceil(4 * turning_radius_m / resolution_m)) + 4
    gx, gy = np.meshgrid(np.arange(-window, window + 1), np.arange(-window, window + 1), indexing="ij")
    px, py = gx.reshape(-1) * resolution_m, gy.reshape(-1) * resolution_m
    prims: list[Primitive] = []
    src = f"generated({resolution_m:g} m, r={turning_radius_m:g} m, {motion_model}, {num_headings})"

    def add(poses: np.ndarray, i: int, j: int, left: bool | None) -> None:
        poses = poses.copy()
        poses[:, 2] = np.mod(poses[:, 2], _TWO_PI)
        prims.append(_make_primitive(poses, i, j, angles, resolution_m, left, src))

    for i, (vx, vy) in enumerate(vecs):
        a0 = angles[i]
        reps = max(1, int(math.ceil(straight_cells / math.hypot(vx, vy) - 1e-9)))
        end = np.array([vx * reps, vy * reps], dtype=np.float64) * resolution_m
        k = max(2, int(math.ceil(np.hypot(*end) / spacing)))
        f = np.linspace(0, 1, k + 1)[1:]
        add(np.column_stack([f * end[0], f * end[1], np.full(k, a0)]), i, i, None)
        for d in range(1, dmax + 1):
            for sign in (1, -1):
                j = (i + sign * d) % num_headings
                delta = wrap_angle(angles[j] - a0)
                u1 = np.array([math.cos(a0), math.sin(a0)])
                u2 = np.array([math.cos(angles[j]), math.sin(angles[j])])
                # P = t1 u1 + t2 u2
                det = u1[0] * u2[1] - u1[1] * u2[0]
                t1 = (px * u2[1] - py * u2[0]) / det
                t2 = (u1[0] * py - u1[1] * px) / det
                r = np.minimum(t1, t2) / math.tan(abs(delta) / 2)
                ok = (t1 > -1e-9) & (t2 > -1e-9) & (r >= turning_radius_m - 1e-9)
                if not np.any(ok):
                    raise ValueError(f"no grid endpoint found for a turn {i} -> {j}; widen the window")
                total = np.where(ok, r * abs(delta) + np.abs(t1 - t2), np.inf)
                best = int(np.argmin(total))
                add(_turn_poses(t1[best], t2[best], r[best], a0, delta, spacing), i, j, delta > 0)
                if motion_model == "diff" or motion_model == "omni":
                    if d == 1:
                        yaw = a0 + np.linspace(0, delta, 4)[1:]
                        add(np.column_stack([np.zeros(3), np.zeros(3), yaw]), i, j, delta > 0)
        if motion_model == "omni":
            q = num_headings // 4
            for side in (q, -q):
                lx, ly = vecs[(i + side) % num_headings]
                end = np.array([lx * reps, ly * reps], dtype=np.float64) * resolution_m
                add(np.column_stack([f * end[0], f * end[1], np.full(k, a0)]), i, i, None)
    return MotionPrimitives(resolution_m, angles, motion_model, turning_radius_m, tuple(prims), source=src)
