"""Scenario parsing: a mapping (as read from YAML) validated into a :class:`~envs.world.scenario_types.Scenario`.

Every problem is one :class:`~envs.world.scenario_types.ScenarioError` naming the key and its
value; unknown keys are accepted with a warning.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Mapping

from envs.world.footprint import _inside, footprint_problem
from envs.world.scenario_types import (
    ELEVATION_KINDS,
    TEXTURE_KINDS,
    Elevation,
    Patch,
    Scenario,
    ScenarioError,
    Surface,
    TextureSpec,
    Wall,
)

# --------------------------------------------------------------------------- limits

#: largest world extent (either side), metres: checked before any raster is allocated
MAX_WORLD_EXTENT_M = 100.0
#: surface friction coefficients must lie in (0, MAX_FRICTION]
MAX_FRICTION = 5.0

# --------------------------------------------------------------------------- parsing helpers

_TOP_KEYS = {
    "name",
    "size",
    "default_surface",
    "surfaces",
    "patches",
    "elevation",
    "walls",
    "start",
    "goal",
    "description",
}


def _fail(key: str, value: Any, why: str) -> ScenarioError:
    shown = repr(value)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    return ScenarioError(f"scenario key '{key}' = {shown}: {why}")


def _warn_unknown(d: Mapping[str, Any], known: set[str], where: str) -> None:
    for k in d:
        if k not in known:
            warnings.warn(f"scenario key '{where}{k}' is not known to this version; ignored", stacklevel=3)


def _require(d: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in d:
        raise _fail(f"{where}{key}", None, "missing required key")
    return d[key]


def _number(v: Any, key: str) -> float:
    if isinstance(v, str) and _is_float_text(v):
        raise _fail(
            key,
            v,
            "is text, not a number: YAML 1.1 reads an exponent without a dot (1e9) as a string; write it as 1.0e+9",
        )
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _fail(key, v, "must be a number")
    if not math.isfinite(float(v)):
        raise _fail(key, v, "must be finite")
    return float(v)


def _is_float_text(v: str) -> bool:
    try:
        float(v)
    except ValueError:
        return False
    return True


def _numbers(v: Any, n: int, key: str) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise _fail(key, v, f"must be a list of {n} numbers")
    return tuple(_number(x, f"{key}[{i}]") for i, x in enumerate(v))


def _mapping(v: Any, key: str) -> Mapping[str, Any]:
    if not isinstance(v, Mapping):
        raise _fail(key, v, "must be a mapping")
    return v


def _string(v: Any, key: str) -> str:
    if not isinstance(v, str) or not v:
        raise _fail(key, v, "must be a non-empty string")
    return v


def _rect(v: Any, key: str, size: tuple[float, float]) -> tuple[float, float, float, float]:
    r = _numbers(v, 4, key)
    if not (r[0] < r[2] and r[1] < r[3]):
        raise _fail(key, v, "must be [x0, y0, x1, y1] with x0 < x1 and y0 < y1")
    if not (_inside(r[0], r[1], size) and _inside(r[2], r[3], size)):
        raise _fail(key, v, f"lies outside the world [0, {size[0]}] x [0, {size[1]}]")
    return r  # type: ignore[return-value]


def _texture(v: Any, key: str, default_seed: int) -> TextureSpec:
    if v is None:
        return TextureSpec(kind=TEXTURE_KINDS[default_seed % len(TEXTURE_KINDS)], seed=default_seed)
    d = _mapping(v, key)
    _warn_unknown(d, {"kind", "seed", "color", "period_m"}, f"{key}.")
    kind = _string(d.get("kind", "tiles"), f"{key}.kind")
    if kind not in TEXTURE_KINDS:
        raise _fail(f"{key}.kind", kind, f"unknown texture kind (known: {', '.join(TEXTURE_KINDS)})")
    seed = d.get("seed", default_seed)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise _fail(f"{key}.seed", seed, "must be a non-negative integer")
    color = None
    if d.get("color") is not None:
        c = _numbers(d["color"], 3, f"{key}.color")
        if any(not 0 <= x <= 255 for x in c):
            raise _fail(f"{key}.color", d["color"], "components must be in [0, 255]")
        color = tuple(int(round(x)) for x in c)
    period = _number(d.get("period_m", 2.0), f"{key}.period_m")
    if period <= 0:
        raise _fail(f"{key}.period_m", period, "must be > 0")
    return TextureSpec(kind=kind, seed=seed, color=color, period_m=period)  # type: ignore[arg-type]


def _surface(name: str, v: Any, index: int) -> Surface:
    key = f"surfaces.{name}"
    d = _mapping(v, key)
    _warn_unknown(d, {"friction", "favorable", "texture", "static_friction"}, f"{key}.")
    friction = _number(_require(d, "friction", f"{key}."), f"{key}.friction")
    if not 0 < friction <= MAX_FRICTION:
        raise _fail(f"{key}.friction", friction, f"must lie in (0, {MAX_FRICTION:g}]")
    fav = _require(d, "favorable", f"{key}.")
    if not isinstance(fav, bool):
        raise _fail(f"{key}.favorable", fav, "must be true or false")
    static = d.get("static_friction")
    if static is not None:
        static = _number(static, f"{key}.static_friction")
        if not 0 < static <= MAX_FRICTION:
            raise _fail(f"{key}.static_friction", static, f"must lie in (0, {MAX_FRICTION:g}]")
    return Surface(
        name=name,
        friction=friction,
        favorable=fav,
        texture=_texture(d.get("texture"), f"{key}.texture", index + 1),
        static_friction=static,
    )


def _patch(v: Any, i: int, surfaces: Mapping[str, Surface], size: tuple[float, float]) -> Patch:
    key = f"patches[{i}]"
    d = _mapping(v, key)
    _warn_unknown(d, {"surface", "rect", "polygon"}, f"{key}.")
    surface = _string(_require(d, "surface", f"{key}."), f"{key}.surface")
    if surface not in surfaces:
        raise _fail(f"{key}.surface", surface, f"unknown surface (known: {', '.join(surfaces)})")
    has_rect, has_poly = "rect" in d, "polygon" in d
    if has_rect == has_poly:
        raise _fail(key, dict(d), "needs exactly one of 'rect' or 'polygon'")
    if has_rect:
        return Patch(surface=surface, rect=_rect(d["rect"], f"{key}.rect", size))
    poly = d["polygon"]
    if not isinstance(poly, (list, tuple)) or len(poly) < 3:
        raise _fail(f"{key}.polygon", poly, "must be a list of at least 3 [x, y] points")
    pts = tuple(_numbers(p, 2, f"{key}.polygon[{j}]") for j, p in enumerate(poly))
    for j, (x, y) in enumerate(pts):
        if not _inside(x, y, size):
            raise _fail(f"{key}.polygon[{j}]", [x, y], f"lies outside the world [0, {size[0]}] x [0, {size[1]}]")
    area2 = sum(
        pts[j][0] * pts[(j + 1) % len(pts)][1] - pts[(j + 1) % len(pts)][0] * pts[j][1] for j in range(len(pts))
    )
    if abs(area2) < 1e-9:
        raise _fail(f"{key}.polygon", poly, "has zero area")
    return Patch(surface=surface, polygon=pts)  # type: ignore[arg-type]


def _elevation(v: Any, i: int, size: tuple[float, float]) -> Elevation:
    key = f"elevation[{i}]"
    d = _mapping(v, key)
    kind = _string(_require(d, "kind", f"{key}."), f"{key}.kind")
    if kind == "ramp":
        _warn_unknown(d, {"kind", "rect", "rise", "axis", "blend_m"}, f"{key}.")
        rect = _rect(_require(d, "rect", f"{key}."), f"{key}.rect", size)
        rise = _number(_require(d, "rise", f"{key}."), f"{key}.rise")
        axis = d.get("axis", "x")
        if axis not in ("x", "y"):
            raise _fail(f"{key}.axis", axis, "must be 'x' or 'y'")
        blend = _number(d.get("blend_m", 0.5), f"{key}.blend_m")
        if blend < 0:
            raise _fail(f"{key}.blend_m", blend, "must be >= 0")
        return Elevation(kind="ramp", rect=rect, rise=rise, axis=axis, blend_m=blend)
    if kind == "bump":
        _warn_unknown(d, {"kind", "center", "radius", "height"}, f"{key}.")
        c = _numbers(_require(d, "center", f"{key}."), 2, f"{key}.center")
        if not _inside(c[0], c[1], size):
            raise _fail(f"{key}.center", list(c), "lies outside the world")
        r = _number(_require(d, "radius", f"{key}."), f"{key}.radius")
        if r <= 0:
            raise _fail(f"{key}.radius", r, "must be > 0")
        h = _number(_require(d, "height", f"{key}."), f"{key}.height")
        return Elevation(kind="bump", center=c, radius=r, height=h)  # type: ignore[arg-type]
    raise _fail(f"{key}.kind", kind, f"unknown elevation kind (known: {', '.join(ELEVATION_KINDS)})")


def _pose(v: Any, key: str, size: tuple[float, float], walls: tuple[Wall, ...]) -> tuple[float, float, float]:
    p = _numbers(v, 3, key)
    problem = footprint_problem(p, size, tuple(w.rect for w in walls))
    if problem:
        raise _fail(key, v, problem)
    return p  # type: ignore[return-value]


def parse_scenario(data: Any, source: str = "<dict>") -> Scenario:
    """Validate a mapping (as read from YAML) into a :class:`Scenario`."""
    d = _mapping(data, "<top level>")
    _warn_unknown(d, _TOP_KEYS, "")
    name = _string(_require(d, "name", ""), "name")
    size = _numbers(_require(d, "size", ""), 2, "size")
    if size[0] <= 0 or size[1] <= 0:
        raise _fail("size", list(size), "both extents must be > 0")
    if max(size) > MAX_WORLD_EXTENT_M:
        raise _fail(
            "size",
            list(size),
            f"an extent exceeds MAX_WORLD_EXTENT_M = {MAX_WORLD_EXTENT_M:g} m "
            "(the ground-truth rasters would not fit in memory)",
        )
    raw_surfaces = _mapping(_require(d, "surfaces", ""), "surfaces")
    if not raw_surfaces:
        raise _fail("surfaces", dict(raw_surfaces), "needs at least one surface")
    surfaces: dict[str, Surface] = {}
    for i, (sname, sv) in enumerate(raw_surfaces.items()):
        surfaces[_string(sname, "surfaces")] = _surface(sname, sv, i)
    default = _string(_require(d, "default_surface", ""), "default_surface")
    if default not in surfaces:
        raise _fail("default_surface", default, f"unknown surface (known: {', '.join(surfaces)})")
    raw_patches = [] if d.get("patches") is None else d["patches"]  # absent or empty: none; 0 or '' is not a list
    if not isinstance(raw_patches, list):
        raise _fail("patches", raw_patches, "must be a list")
    patches = tuple(_patch(p, i, surfaces, size) for i, p in enumerate(raw_patches))  # type: ignore[arg-type]
    raw_elev = [] if d.get("elevation") is None else d["elevation"]  # absent or empty: none; 0 or '' is not a list
    if not isinstance(raw_elev, list):
        raise _fail("elevation", raw_elev, "must be a list")
    elevation = tuple(_elevation(e, i, size) for i, e in enumerate(raw_elev))  # type: ignore[arg-type]
    raw_walls = [] if d.get("walls") is None else d["walls"]  # absent or empty: none; 0 or '' is not a list
    if not isinstance(raw_walls, list):
        raise _fail("walls", raw_walls, "must be a list")
    walls = []
    for i, w in enumerate(raw_walls):
        wd = _mapping(w, f"walls[{i}]")
        _warn_unknown(wd, {"rect", "height"}, f"walls[{i}].")
        h = _number(wd.get("height", 0.5), f"walls[{i}].height")
        if h <= 0:
            raise _fail(f"walls[{i}].height", h, "must be > 0")
        walls.append(Wall(rect=_rect(_require(wd, "rect", f"walls[{i}]."), f"walls[{i}].rect", size), height=h))  # type: ignore[arg-type]
    start = _pose(_require(d, "start", ""), "start", size, tuple(walls))  # type: ignore[arg-type]
    goal = _pose(_require(d, "goal", ""), "goal", size, tuple(walls))  # type: ignore[arg-type]
    desc = d.get("description", "")
    if not isinstance(desc, str):
        raise _fail("description", desc, "must be a string")
    return Scenario(
        name=name,
        size=size,
        default_surface=default,
        surfaces=surfaces,  # type: ignore[arg-type]
        patches=patches,
        start=start,
        goal=goal,
        elevation=elevation,
        walls=tuple(walls),
        description=desc.strip(),
        source=source,
    )
