"""The scenario generator (envs.world.generator): valid worlds with a bad-free oracle route."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from envs.world.generator import (
    FAVORABLE_MIN_FRICTION,
    GenerationError,
    GeneratorConfig,
    draw_scenario_dict,
    generate_scenario,
)
from envs.world.groundtruth import GroundTruth
from envs.world.scenario import footprint_problem, parse_scenario
from scripts.benchmark import oracle_route_check


def test_fifty_seeds_give_valid_worlds_with_a_bad_free_oracle_route():
    c = GeneratorConfig()
    kinds_seen, frictions = set(), []
    for seed in range(50):
        g = generate_scenario(seed, c, accept=lambda s: oracle_route_check(s).reason or None)
        # the written file is the scenario: it round-trips through YAML and the contract parser
        scn = parse_scenario(yaml.safe_load(yaml.safe_dump(g.data)))
        assert scn == g.scenario
        assert 12.0 <= scn.goal_distance_m() <= 18.0
        for pose in (scn.start, scn.goal):
            assert footprint_problem(pose, scn.size) is None
        fav = [s for s in scn.surfaces.values() if s.favorable]
        bad = [s for s in scn.surfaces.values() if not s.favorable]
        assert fav and bad and scn.surfaces[scn.default_surface].favorable
        for s in scn.surfaces.values():
            assert 0.25 <= s.friction <= 1.1
            assert s.favorable == (s.friction >= FAVORABLE_MIN_FRICTION)
            frictions.append(s.friction)
        kinds = [s.texture.kind for s in scn.surfaces.values()]
        assert len(set(kinds)) == len(kinds)  # surfaces look different
        kinds_seen |= set(kinds)
        gt = GroundTruth(scn)
        assert all(gt.area_m2()[s.name] > 0 for s in bad)  # every unfavourable surface is on the ground
        t = np.linspace(0, 1, 400)
        (x0, y0, _), (x1, y1, _) = scn.start, scn.goal
        assert not gt.favorable_at(x0 + t * (x1 - x0), y0 + t * (y1 - y0)).all()  # straight is bad
        route = oracle_route_check(scn)  # checked again, independently of the generator's loop
        assert route.ok and route.clearance_m >= 0.2 and route.length_m >= scn.goal_distance_m() - 0.3
    assert len(kinds_seen) >= 6 and min(frictions) < 0.35 and max(frictions) > 1.0


def test_a_seed_always_gives_the_same_world_and_seeds_differ():
    assert generate_scenario(5).data == generate_scenario(5).data
    assert generate_scenario(5).data != generate_scenario(6).data
    assert draw_scenario_dict(5, 0) != draw_scenario_dict(5, 1)


def test_layouts_vary_rectangles_polygons_and_elevation():
    data = [generate_scenario(s).data for s in range(30)]
    patches = [p for d in data for p in d["patches"]]
    assert any("rect" in p for p in patches) and any("polygon" in p for p in patches)
    kinds = {e["kind"] for d in data for e in d["elevation"]}
    assert kinds == {"ramp", "bump"}
    tinted = [s["texture"].get("color") is not None for d in data for s in d["surfaces"].values()]
    assert 0 < sum(tinted) < len(tinted)
    periods = {s["texture"]["period_m"] for d in data for s in d["surfaces"].values()}
    assert len(periods) > 10 and all(1.0 <= p <= 3.0 for p in periods)


def test_a_refusing_check_exhausts_the_attempts_with_its_reason():
    with pytest.raises(GenerationError, match="never"):
        generate_scenario(0, GeneratorConfig(max_attempts=3), accept=lambda s: "never")


def test_the_accept_check_decides():
    calls = []

    def second_only(s):
        calls.append(s.name)
        return None if len(calls) >= 2 else "first refused"

    g = generate_scenario(3, accept=second_only)
    assert g.attempts >= 2 and len(calls) == 2


@pytest.mark.parametrize(
    "bad",
    [
        {"favorable_friction": (0.5, 1.1)},  # overlaps the unfavourable label range
        {"unfavorable_friction": (0.25, 0.7)},
        {"n_unfavorable": (0, 2)},
        {"n_unfavorable": (4, 6), "n_extra_favorable": (0, 2)},  # more surfaces than texture kinds
        {"goal_distance_m": (12.0, 40.0)},
    ],
)
def test_config_refuses_inconsistent_ranges(bad):
    with pytest.raises(ValueError, match="GeneratorConfig"):
        GeneratorConfig(**bad)


def test_sizes_are_whole_cells():
    for s in range(20):
        sx, sy = generate_scenario(s).data["size"]
        for v in (sx, sy):
            assert math.isclose(v / 0.5, round(v / 0.5))
