"""Motion primitives: both Nav2 file formats load; generated sets respect grid and turning radius."""

from __future__ import annotations

import collections
import json
import math

import numpy as np
import pytest

from planning.primitives import (
    MAX_TURNING_RADIUS_CELLS,
    generate_primitives,
    lattice_vectors,
    load_nav2_primitives,
)


@pytest.mark.parametrize(
    "model,count,kinds",
    [
        ("ackermann", 72, {"turn": 56, "straight": 16}),  # format 1.0 (angles)
        ("diff", 104, {"turn": 56, "rotate": 32, "straight": 16}),  # newer format (indices)
        ("omni", 136, {"turn": 56, "rotate": 32, "lateral": 32, "straight": 16}),
    ],
)
def test_nav2_files_load(nav2_file, model, count, kinds):
    prims = load_nav2_primitives(nav2_file(model))
    assert prims.num_headings == 16 and prims.motion_model == model
    assert len(prims.primitives) == count
    assert dict(collections.Counter(p.kind for p in prims.primitives)) == kinds
    raw = json.loads(nav2_file(model).read_text())
    assert prims.resolution_m == raw["lattice_metadata"]["grid_resolution"]
    for p in prims.primitives:
        # the end pose lies on the grid and has the end heading's yaw
        assert np.allclose(p.poses[-1, :2], np.array(p.end_cell) * prims.resolution_m, atol=1e-3)
        dyaw = p.poses[-1, 2] - prims.heading_angles[p.end_heading]
        assert abs(math.atan2(math.sin(dyaw), math.cos(dyaw))) < 1e-3


def test_format_1_start_pose_is_dropped(nav2_file):
    prims = load_nav2_primitives(nav2_file("ackermann"))
    straight = [p for p in prims.for_heading(0) if p.kind == "straight"][0]
    assert straight.end_cell == (2, 0) and straight.length_m == pytest.approx(0.2)
    assert np.hypot(*straight.poses[0, :2]) > 1e-6


def test_resolution_mismatch_is_refused_with_reason(nav2_file):
    prims = load_nav2_primitives(nav2_file("diff"))
    prims.check_resolution(0.05)
    with pytest.raises(ValueError, match=r"0.05 m grid, but the costmap's resolution is 0.1 m"):
        prims.check_resolution(0.1)


def test_not_a_lattice_file(tmp_path):
    (tmp_path / "x.json").write_text(json.dumps({"primitives": []}))
    with pytest.raises(ValueError, match="not a Nav2 lattice file"):
        load_nav2_primitives(tmp_path / "x.json")


@pytest.mark.parametrize("model", ["ackermann", "diff", "omni"])
@pytest.mark.parametrize("res,radius", [(0.1, 0.5), (0.05, 0.4), (1.0, 2.0)])
def test_generated_primitives_respect_grid_and_radius(model, res, radius):
    prims = generate_primitives(res, radius, model, 16)
    assert prims.num_headings == 16
    kinds = collections.Counter(p.kind for p in prims.primitives)
    assert kinds["straight"] == 16 and kinds["turn"] == 64
    assert kinds["rotate"] == (32 if model in ("diff", "omni") else 0)
    assert kinds["lateral"] == (32 if model == "omni" else 0)
    for p in prims.primitives:
        assert np.allclose(p.poses[-1, :2], np.array(p.end_cell) * res, atol=1e-9)
        assert abs(math.remainder(p.poses[-1, 2] - prims.heading_angles[p.end_heading], 2 * math.pi)) < 1e-9
        if p.kind == "turn":
            xy = np.vstack([[0, 0], p.poses[:, :2]])
            ds = np.hypot(*np.diff(xy, axis=0).T)
            yaw = np.r_[prims.heading_angles[p.start_heading], p.poses[:, 2]]
            dyaw = np.abs(np.remainder(np.diff(yaw) + math.pi, 2 * math.pi) - math.pi)
            assert np.all(dyaw <= ds / radius * (1 + 1e-6) + 1e-9), "turns tighter than the radius"


def test_lattice_vectors_and_bad_heading_count():
    v = lattice_vectors(16)
    assert v[:4] == [(1, 0), (2, 1), (1, 1), (1, 2)] and v[4] == (0, 1) and len(set(v)) == 16
    with pytest.raises(ValueError, match="num_headings"):
        generate_primitives(0.1, 0.5, "diff", 12)
    with pytest.raises(ValueError, match="motion_model"):
        generate_primitives(0.1, 0.5, "tank", 16)


def test_a_turning_radius_beyond_the_generators_window_is_refused():
    """The search window spans four radii each way: 1e10 m once ran out of memory instead."""
    res = 0.1
    with pytest.raises(ValueError, match=f"at most {MAX_TURNING_RADIUS_CELLS}"):
        generate_primitives(res, 1e10)
    with pytest.raises(ValueError, match="cells of 0.1 m"):
        generate_primitives(res, (MAX_TURNING_RADIUS_CELLS + 1) * res)
    assert generate_primitives(res, 2.0).turning_radius_m == 2.0  # 20 cells: well inside
