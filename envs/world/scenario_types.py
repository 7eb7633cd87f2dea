"""Scenario data: the frozen dataclasses a scenario file parses into (:mod:`envs.world.scenario`).

A :class:`Scenario` holds surfaces (:class:`Surface`, each with a :class:`TextureSpec`), the
patches that paint them (:class:`Patch`), elevation features (:class:`Elevation`) and walls
(:class:`Wall`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

TEXTURE_KINDS = ("tiles", "noise", "stripes", "gravel", "grass", "checker", "planks")
ELEVATION_KINDS = ("ramp", "bump")


class ScenarioError(ValueError):
    """A malformed scenario; the message names the key and the value."""


@dataclass(frozen=True)
class TextureSpec:
    """A procedural texture: ``kind`` (one of :data:`TEXTURE_KINDS`), ``seed``, an optional
    base ``color`` (RGB 0-255) and the ground length one texture image spans (``period_m``)."""

    kind: str = "tiles"
    seed: int = 0
    color: tuple[int, int, int] | None = None
    period_m: float = 2.0


@dataclass(frozen=True)
class Surface:
    """One ground material. ``friction`` is Bullet's lateral friction coefficient of the
    contact (the feet have 1.0, so this is the contact's value); ``static_friction`` is kept
    for the record (Bullet has a single coefficient)."""

    name: str
    friction: float
    favorable: bool
    texture: TextureSpec
    static_friction: float | None = None


@dataclass(frozen=True)
class Patch:
    """A surface painted over a region: an axis-aligned ``rect`` (x0, y0, x1, y1) or a
    ``polygon`` of (x, y) vertices; exactly one of them is set."""

    surface: str
    rect: tuple[float, float, float, float] | None = None
    polygon: tuple[tuple[float, float], ...] | None = None

    def vertices(self) -> tuple[tuple[float, float], ...]:
        if self.polygon is not None:
            return self.polygon
        x0, y0, x1, y1 = self.rect  # type: ignore[misc]
        return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


@dataclass(frozen=True)
class Elevation:
    """A smooth height feature.

    ``ramp``: inside ``rect`` the ground rises by ``rise`` metres along ``axis`` ("x" or
    "y"), from 0 at the rect's low edge to ``rise`` at its high edge (a smoothstep, so the
    slope is continuous), and stays at ``rise`` beyond the high edge within the rect's
    span across the axis; the sides across the axis blend to zero over ``blend_m``.
    ``bump``: a raised-cosine hill of ``height`` and ``radius`` at ``center``.
    """

    kind: str
    rect: tuple[float, float, float, float] | None = None
    rise: float = 0.0
    axis: str = "x"
    blend_m: float = 0.5
    center: tuple[float, float] | None = None
    radius: float = 0.0
    height: float = 0.0


@dataclass(frozen=True)
class Wall:
    """A static box obstacle standing on ``rect``, ``height`` metres above the highest ground under it
    (its bottom on the lowest, so it stands on a slope too; planning: lethal)."""

    rect: tuple[float, float, float, float]
    height: float = 0.5


@dataclass(frozen=True)
class Scenario:
    name: str
    size: tuple[float, float]
    default_surface: str
    surfaces: Mapping[str, Surface]
    patches: tuple[Patch, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    elevation: tuple[Elevation, ...] = ()
    walls: tuple[Wall, ...] = ()
    description: str = ""
    source: str = field(default="", compare=False)

    @property
    def surface_names(self) -> tuple[str, ...]:
        """Surface names in file order; a surface's index in label rasters is its position here."""
        return tuple(self.surfaces)

    def goal_distance_m(self) -> float:
        return math.hypot(self.goal[0] - self.start[0], self.goal[1] - self.start[1])
