"""The robot's footprint against a world: start and goal poses must fit inside it, clear of walls."""

from __future__ import annotations

import math

#: the robot footprint (length, width) in metres that start and goal must fit, at their yaw
FOOTPRINT_M = (0.70, 0.31)


def _inside(x: float, y: float, size: tuple[float, float]) -> bool:
    return 0.0 <= x <= size[0] and 0.0 <= y <= size[1]


def footprint_corners(pose: tuple[float, float, float]) -> list[tuple[float, float]]:
    """Corners of the robot's :data:`FOOTPRINT_M` rectangle centred at ``pose`` = (x, y, yaw)."""
    x, y, yaw = pose
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = FOOTPRINT_M[0] / 2, FOOTPRINT_M[1] / 2
    return [(x + c * a - s * b, y + s * a + c * b) for a, b in ((hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw))]


def _overlaps(poly: list[tuple[float, float]], rect: tuple[float, float, float, float]) -> bool:
    """Separating-axis test of a convex polygon against an axis-aligned rectangle."""
    x0, y0, x1, y1 = rect
    box = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    axes = [(1.0, 0.0), (0.0, 1.0)]
    for (ax, ay), (bx, by) in zip(poly, poly[1:] + poly[:1]):
        axes.append((ay - by, bx - ax))
    for nx, ny in axes:
        pa = [nx * px + ny * py for px, py in poly]
        pb = [nx * px + ny * py for px, py in box]
        if max(pa) < min(pb) or max(pb) < min(pa):
            return False
    return True


def footprint_problem(
    pose: tuple[float, float, float],
    size: tuple[float, float],
    walls: tuple[tuple[float, float, float, float], ...] = (),
) -> str | None:
    """Why the robot's footprint at ``pose`` does not fit the world, or ``None`` when it does.

    The footprint is the :data:`FOOTPRINT_M` rectangle at the pose's yaw; all four corners
    must lie inside the world and the rectangle must not touch a wall.
    """
    corners = footprint_corners(pose)
    if not all(_inside(cx, cy, size) for cx, cy in corners):
        return (
            f"the {FOOTPRINT_M[0]:g} x {FOOTPRINT_M[1]:g} m footprint at this yaw leaves the world "
            f"[0, {size[0]:g}] x [0, {size[1]:g}]"
        )
    for j, rect in enumerate(walls):
        if _overlaps(corners, rect):
            return f"the {FOOTPRINT_M[0]:g} x {FOOTPRINT_M[1]:g} m footprint at this yaw touches walls[{j}]"
    return None
