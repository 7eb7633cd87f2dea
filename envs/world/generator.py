"""Seeded scenario generator: unseen worlds for the generated-worlds benchmark (``go2trav benchmark``).

:func:`generate_scenario` draws one scenario (the YAML contract of DESIGN.md, as a plain
dict that :func:`~envs.world.scenario.parse_scenario` accepts and ``yaml.safe_dump`` writes)
from a seed and a frozen :class:`GeneratorConfig`. What varies from seed to seed:

* **surfaces**: one favourable default ground, up to ``n_extra_favorable`` further favourable
  surfaces and ``n_unfavorable`` unfavourable ones. Each has its own texture kind (distinct
  within the world, so surfaces look different), texture seed, optional RGB tint and texture
  period. Frictions lie in ``[0.25, 1.1]``: favourable surfaces draw from
  ``favorable_friction`` (0.7-1.1), unfavourable ones from ``unfavorable_friction``
  (0.25-0.5). The label rule is the friction: favourable iff friction >= 0.6; the gap between
  the two ranges keeps the labels unambiguous for the robot (slip grows as friction falls).
* **layout**: ``n_patches`` patches, each an axis-aligned rectangle or a convex polygon
  (4-6 vertices), some of them centred on the straight start-goal line so that the shortest
  route crosses bad ground; optional elevation (a ramp across the world, bumps).
* **start and goal**: ``goal_distance_m`` (12-18 m) apart, ``edge_margin_m`` inside the
  world, each on favourable ground with ``pose_clearance_m`` of it around the pose; with
  ``require_crossing`` (default) the straight segment between them crosses unfavourable
  ground, so walking straight is never the answer.

A draw is kept only when it parses (the scenario contract), passes :func:`layout_problem`
(every surface visible, clear start and goal, a crossing), and, when ``accept`` is given,
when ``accept(scenario)`` returns ``None``; otherwise the next attempt is drawn (attempt k
uses the random stream ``(seed, k)``, so a seed always gives the same world). ``envs`` must
not import ``planning``, so the route check (the oracle planner on the ground-truth raster,
:func:`planning.oracle_route.bad_free_route`) is passed in as ``accept`` by the caller
(``scripts/benchmark.py``, the tests).

Example::

    from envs.world.generator import GeneratorConfig, generate_scenario

    g = generate_scenario(7)                 # GeneratedScenario(data, scenario, attempts)
    yaml.safe_dump(g.data)                   # a scenario file any command loads
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from envs.world.groundtruth import GroundTruth
from envs.world.scenario import TEXTURE_KINDS, Scenario, ScenarioError, parse_scenario

#: favourable iff friction >= this (the generator's label rule; see the module docstring)
FAVORABLE_MIN_FRICTION = 0.6


@dataclass(frozen=True)
class GeneratorConfig:
    """The distribution worlds are drawn from (ranges are inclusive ``(lo, hi)``)."""

    size_x_m: tuple[float, float] = (20.0, 26.0)
    size_y_m: tuple[float, float] = (14.0, 18.0)
    size_step_m: float = 0.5  # sizes are multiples of this
    favorable_friction: tuple[float, float] = (0.7, 1.1)
    unfavorable_friction: tuple[float, float] = (0.25, 0.5)
    n_unfavorable: tuple[int, int] = (1, 3)
    n_extra_favorable: tuple[int, int] = (0, 1)
    n_patches: tuple[int, int] = (3, 6)
    patch_extent_m: tuple[float, float] = (2.0, 5.0)
    polygon_share: float = 0.4  # share of patches drawn as polygons (the rest rectangles)
    on_line_share: float = 0.5  # share of patches centred on the start-goal line
    tint_share: float = 0.6  # share of surfaces with a random RGB tint (the rest: the kind's palette)
    texture_period_m: tuple[float, float] = (1.0, 3.0)
    ramp_chance: float = 0.5
    ramp_rise_m: float = 0.12  # |rise| at most this
    ramp_length_m: tuple[float, float] = (1.5, 3.0)
    n_bumps: tuple[int, int] = (0, 2)
    bump_height_m: tuple[float, float] = (0.03, 0.10)
    bump_radius_m: tuple[float, float] = (0.8, 2.0)
    goal_distance_m: tuple[float, float] = (12.0, 18.0)
    edge_margin_m: float = 1.5
    pose_clearance_m: float = 0.6
    min_surface_area_m2: float = 2.0  # every surface shows at least this much ground
    require_crossing: bool = True
    max_attempts: int = 200

    def __post_init__(self) -> None:
        for key in ("favorable_friction", "unfavorable_friction"):
            lo, hi = getattr(self, key)
            if not 0.0 < lo <= hi:
                raise ValueError(f"GeneratorConfig.{key} must be 0 < lo <= hi, got {(lo, hi)}")
        if self.favorable_friction[0] < FAVORABLE_MIN_FRICTION or self.unfavorable_friction[1] >= (
            FAVORABLE_MIN_FRICTION
        ):
            raise ValueError(
                f"GeneratorConfig: favourable frictions must be >= {FAVORABLE_MIN_FRICTION} and unfavourable "
                f"ones below it, got {self.favorable_friction} and {self.unfavorable_friction}"
            )
        n_surf = 1 + self.n_extra_favorable[1] + self.n_unfavorable[1]
        if n_surf > len(TEXTURE_KINDS):
            raise ValueError(f"GeneratorConfig: at most {len(TEXTURE_KINDS)} surfaces (texture kinds), got {n_surf}")
        if self.n_unfavorable[0] < 1 or self.max_attempts < 1:
            raise ValueError("GeneratorConfig: n_unfavorable must start at >= 1 and max_attempts be >= 1")
        if self.goal_distance_m[1] > math.hypot(self.size_x_m[0], self.size_y_m[0]) - 2 * self.edge_margin_m:
            raise ValueError("GeneratorConfig: goal_distance_m does not fit the smallest world")


@dataclass(frozen=True)
class GeneratedScenario:
    """One accepted draw: the scenario file's ``data``, the parsed ``scenario``, and how many
    ``attempts`` it took (1 = the first draw passed)."""

    data: dict
    scenario: Scenario
    attempts: int


class GenerationError(RuntimeError):
    """No draw passed the checks within ``max_attempts``."""


def _uniform(rng: np.random.Generator, r: tuple[float, float]) -> float:
    return float(rng.uniform(r[0], r[1]))


def _integer(rng: np.random.Generator, r: tuple[int, int]) -> int:
    return int(rng.integers(r[0], r[1] + 1))


def _surfaces(rng: np.random.Generator, c: GeneratorConfig) -> tuple[dict, list[str], list[str]]:
    n_fav = 1 + _integer(rng, c.n_extra_favorable)
    n_bad = _integer(rng, c.n_unfavorable)
    kinds = [str(k) for k in rng.permutation(TEXTURE_KINDS)[: n_fav + n_bad]]
    good = [f"ground{i}" for i in range(n_fav)]
    bad = [f"slippery{i}" for i in range(n_bad)]
    surfaces = {}
    for name, kind in zip(good + bad, kinds):
        texture: dict = {
            "kind": kind,
            "seed": int(rng.integers(0, 10_000)),
            "period_m": round(_uniform(rng, c.texture_period_m), 2),
        }
        if rng.random() < c.tint_share:
            texture["color"] = [int(v) for v in rng.integers(40, 230, 3)]
        friction = _uniform(rng, c.favorable_friction if name in good else c.unfavorable_friction)
        surfaces[name] = {"friction": round(friction, 3), "favorable": name in good, "texture": texture}
    return surfaces, good, bad


def _poses(rng: np.random.Generator, c: GeneratorConfig, size: tuple[float, float]):
    m = c.edge_margin_m
    for _ in range(1000):
        sx, sy = _uniform(rng, (m, size[0] - m)), _uniform(rng, (m, size[1] - m))
        d, a = _uniform(rng, c.goal_distance_m), _uniform(rng, (-math.pi, math.pi))
        gx, gy = sx + d * math.cos(a), sy + d * math.sin(a)
        if m <= gx <= size[0] - m and m <= gy <= size[1] - m:
            heading = math.atan2(gy - sy, gx - sx)
            start = [round(sx, 3), round(sy, 3), round(heading + _uniform(rng, (-0.5, 0.5)), 3)]
            goal = [round(gx, 3), round(gy, 3), round(heading + _uniform(rng, (-0.5, 0.5)), 3)]
            return start, goal
    raise GenerationError(f"no start/goal {c.goal_distance_m} m apart fits a {size} m world")


def _patch(rng: np.random.Generator, c: GeneratorConfig, surface: str, centre: np.ndarray, size) -> dict:
    w, h = _uniform(rng, c.patch_extent_m), _uniform(rng, c.patch_extent_m)
    if rng.random() >= c.polygon_share:
        cx, cy = float(centre[0]), float(centre[1])
        x0, y0 = max(0.0, cx - w / 2), max(0.0, cy - h / 2)
        x1, y1 = min(size[0], cx + w / 2), min(size[1], cy + h / 2)
        return {"surface": surface, "rect": [round(x0, 3), round(y0, 3), round(x1, 3), round(y1, 3)]}
    n = _integer(rng, (4, 6))  # a convex polygon: sorted angles on an ellipse, radii jittered
    ang = np.sort(rng.uniform(0, 2 * math.pi, n))
    rad = rng.uniform(0.7, 1.0, n)
    rot = _uniform(rng, (0, math.pi))
    px, py = 0.5 * w * rad * np.cos(ang), 0.5 * h * rad * np.sin(ang)
    x = np.clip(centre[0] + px * math.cos(rot) - py * math.sin(rot), 0.0, size[0])
    y = np.clip(centre[1] + px * math.sin(rot) + py * math.cos(rot), 0.0, size[1])
    return {"surface": surface, "polygon": np.column_stack([x, y]).round(3).tolist()}


def _elevation(rng: np.random.Generator, c: GeneratorConfig, size: tuple[float, float]) -> list[dict]:
    out = []
    if rng.random() < c.ramp_chance:
        axis = str(rng.choice(["x", "y"]))
        k = 0 if axis == "x" else 1
        length = _uniform(rng, c.ramp_length_m)
        a0 = _uniform(rng, (0.2 * size[k], 0.8 * size[k] - length))
        rect = [a0, 0.0, a0 + length, size[1]] if axis == "x" else [0.0, a0, size[0], a0 + length]
        rise = _uniform(rng, (-c.ramp_rise_m, c.ramp_rise_m))
        out.append({"kind": "ramp", "rect": [round(v, 3) for v in rect], "rise": round(rise, 3), "axis": axis})
    for _ in range(_integer(rng, c.n_bumps)):
        out.append(
            {
                "kind": "bump",
                "center": [round(_uniform(rng, (0, size[0])), 3), round(_uniform(rng, (0, size[1])), 3)],
                "radius": round(_uniform(rng, c.bump_radius_m), 3),
                "height": round(_uniform(rng, c.bump_height_m), 3),
            }
        )
    return out


def draw_scenario_dict(seed: int, attempt: int = 0, config: GeneratorConfig = GeneratorConfig()) -> dict:
    """One raw draw (not yet checked) from the random stream ``(seed, attempt)``."""
    c = config
    rng = np.random.default_rng([int(seed), int(attempt)])
    # sizes on a 0.5 m step: whole cells at every map resolution in use (a map of ceil(size / res)
    # cells and a ground-truth raster of round(size / res) cells disagree otherwise)
    size = tuple(round(_uniform(rng, r) / c.size_step_m) * c.size_step_m for r in (c.size_x_m, c.size_y_m))
    surfaces, good, bad = _surfaces(rng, c)
    start, goal = _poses(rng, c, size)
    a, b = np.asarray(start[:2]), np.asarray(goal[:2])
    patches = []
    for i in range(_integer(rng, c.n_patches)):
        # every unfavourable surface gets a patch; later patches may also be extra favourable ground
        surface = bad[i] if i < len(bad) else str(rng.choice(bad + good[1:]))
        if rng.random() < c.on_line_share:
            centre = a + _uniform(rng, (0.25, 0.75)) * (b - a)
        else:
            centre = np.array([_uniform(rng, (0, size[0])), _uniform(rng, (0, size[1]))])
        patches.append(_patch(rng, c, surface, centre, size))
    return {
        "name": f"generated_s{seed}",
        "description": f"drawn by envs.world.generator (seed {seed}, attempt {attempt})",
        "size": list(size),
        "default_surface": good[0],
        "surfaces": surfaces,
        "patches": patches,
        "elevation": _elevation(rng, c, size),
        "start": start,
        "goal": goal,
    }


def layout_problem(scenario: Scenario, config: GeneratorConfig = GeneratorConfig()) -> str | None:
    """Why a parsed draw is refused, or ``None``: a surface covering less than
    ``min_surface_area_m2`` (later patches may hide earlier ones), start or goal within
    ``pose_clearance_m`` of unfavourable ground, or (``require_crossing``) a straight start-goal
    segment that misses unfavourable ground."""
    gt = GroundTruth(scenario)
    area = gt.area_m2()
    small = sorted(n for n in scenario.surfaces if area.get(n, 0.0) < config.min_surface_area_m2)
    if small:
        return f"surfaces {small} cover less than {config.min_surface_area_m2} m^2"
    r = config.pose_clearance_m
    ang = np.linspace(0, 2 * math.pi, 16, endpoint=False)
    rings = np.concatenate([[0.0], np.full(16, r / 2), np.full(16, r)])
    dirs = np.concatenate([[0.0], ang, ang])
    for name, pose in (("start", scenario.start), ("goal", scenario.goal)):
        x, y = pose[0] + rings * np.cos(dirs), pose[1] + rings * np.sin(dirs)
        if not np.all(gt.favorable_at(x, y)):
            return f"{name} lies within {r} m of unfavourable ground"
    if config.require_crossing:
        t = np.linspace(0.0, 1.0, 400)
        (x0, y0, _), (x1, y1, _) = scenario.start, scenario.goal
        if np.all(gt.favorable_at(x0 + t * (x1 - x0), y0 + t * (y1 - y0))):
            return "the straight start-goal segment crosses no unfavourable ground"
    return None


def generate_scenario(
    seed: int,
    config: GeneratorConfig = GeneratorConfig(),
    accept: Callable[[Scenario], str | None] | None = None,
) -> GeneratedScenario:
    """The first draw of ``seed`` that parses, has clear start and goal and passes ``accept``
    (``accept(scenario)`` returns ``None`` or the reason it refuses); :class:`GenerationError`
    after ``config.max_attempts`` draws, with the last reason."""
    reason = "no attempt"
    for attempt in range(config.max_attempts):
        data = draw_scenario_dict(seed, attempt, config)
        try:
            scenario = parse_scenario(data, source=f"generator seed {seed} attempt {attempt}")
        except ScenarioError as exc:
            reason = str(exc)
            continue
        reason = layout_problem(scenario, config) or (accept(scenario) if accept else None)
        if reason is None:
            return GeneratedScenario(data, scenario, attempt + 1)
    raise GenerationError(f"seed {seed}: no draw passed in {config.max_attempts} attempts (last: {reason})")
