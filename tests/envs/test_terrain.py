"""Worlds from scenarios: build time, determinism, ground truth vs PyBullet, continuity."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from envs.world.generator import generate_scenario
from envs.world.groundtruth import GroundTruth
from envs.world.scenario import TEXTURE_KINDS, TextureSpec, load_scenario, parse_scenario
from envs.world.terrain import build_world
from envs.world.textures import make_texture


def test_paper_sim_builds_fast_and_deterministically():
    scn = load_scenario("paper_sim")
    w1 = build_world(scn)
    w2 = build_world(scn)
    try:
        assert w1.build_s <= 5.0 and w2.build_s <= 5.0
        for name in scn.surfaces:
            assert w1.textures[name].tobytes() == w2.textures[name].tobytes()
        for res in (0.05, 0.1, 0.37):
            assert np.array_equal(w1.ground_truth.label_raster(res), w2.ground_truth.label_raster(res))
            assert np.array_equal(w1.ground_truth.height_raster(res), w2.ground_truth.height_raster(res))
    finally:
        w1.close()
        w2.close()


def test_textures_are_distinct_per_kind_and_seamless():
    imgs = {k: make_texture(TextureSpec(kind=k, seed=3)).astype(float) for k in TEXTURE_KINDS}
    means = np.array([im.reshape(-1, 3).mean(0) for im in imgs.values()])
    d = np.linalg.norm(means[:, None] - means[None], axis=-1)
    assert d[np.triu_indices(len(means), 1)].min() > 10.0  # mean colours differ
    assert not np.array_equal(make_texture(TextureSpec("noise", 1)), make_texture(TextureSpec("noise", 2)))
    for k, im in imgs.items():
        # the wrap-around column step is no larger than the largest step inside the image
        for axis in (0, 1):
            inner = np.abs(np.diff(im, axis=axis)).mean(axis=(1 - axis, 2))
            seam = np.abs(np.take(im, 0, axis=axis) - np.take(im, -1, axis=axis)).mean()
            assert seam <= inner.max() + 1.0, (k, axis)


def _drop_sphere(world, x, y):
    cid = world.client_id
    z = world.ground_truth.height_at(x, y) + 0.1
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=0.03, physicsClientId=cid)
    body = p.createMultiBody(0.5, col, basePosition=[x, y, z], physicsClientId=cid)
    for _ in range(200):
        p.stepSimulation(physicsClientId=cid)
    contacts = p.getContactPoints(bodyA=body, physicsClientId=cid)
    p.removeBody(body, physicsClientId=cid)
    return contacts


def test_ground_truth_matches_pybullet_contacts():
    scn = load_scenario("paper_sim")
    with build_world(scn) as world:
        gt = world.ground_truth
        rng = np.random.default_rng(0)
        checked = set()
        # points well inside cells of each surface (not on the ramp, so the sphere stays put)
        for _ in range(60):
            x, y = rng.uniform(0.5, 15.0), rng.uniform(0.5, 19.5)
            contacts = _drop_sphere(world, x, y)
            assert contacts, (x, y)
            body = contacts[0][2]
            assert world.surface_of_body(body) == gt.surface_at(x, y)
            assert world.friction_of_body(body) == pytest.approx(gt.friction_at(x, y))
            checked.add(gt.surface_at(x, y))
        assert checked == set(scn.surfaces)


def test_heights_continuous_across_borders_and_match_contact():
    scn = load_scenario("paper_sim")
    with build_world(scn) as world:
        gt = world.ground_truth
        # a ray straight down hits the mesh where height_at says, on ramps, bumps and borders
        xs = np.array([15.6, 16.5, 17.4, 10.5, 11.2, 6.5, 14.5, 8.0])
        ys = np.array([10.0, 3.0, 17.0, 16.8, 16.0, 10.0, 5.5, 2.5])
        hits = p.rayTestBatch(
            [[x, y, 2.0] for x, y in zip(xs, ys)],
            [[x, y, -1.0] for x, y in zip(xs, ys)],
            physicsClientId=world.client_id,
        )
        for (x, y), h in zip(zip(xs, ys), hits):
            assert h[0] >= 0
            assert h[3][2] == pytest.approx(gt.height_at(x, y), abs=1e-4)
        # no steps: neighbouring vertex heights differ by the smooth slope only
        H = gt.vertex_heights
        assert np.abs(np.diff(H, axis=0)).max() < 0.02 and np.abs(np.diff(H, axis=1)).max() < 0.02


@pytest.mark.parametrize("seed", range(6))
def test_generated_scenarios_build(seed):
    scn = parse_scenario(generate_scenario(seed).data)
    with build_world(scn) as world:
        gt = world.ground_truth
        assert set(world.body_surface.values()) == {n for n, a in gt.area_m2().items() if a > 0}
        raster = gt.label_raster(0.25)
        assert raster.shape == (max(1, round(scn.size[0] / 0.25)), max(1, round(scn.size[1] / 0.25)))


def test_label_raster_at_any_resolution_agrees_with_point_queries():
    gt = GroundTruth(load_scenario("paper_sim"))
    r = gt.label_raster(0.5)
    assert r.shape == (60, 40)
    assert gt.surface_names[r[20, 20]] == gt.surface_at(10.25, 10.25) == "ice"
    fav = gt.favorable_raster(0.5)
    assert fav.dtype == bool and fav[2, 20] and not fav[20, 20]


def test_point_height_equals_the_array_path():
    """The scalar fast path of ``height_at`` does the array path's arithmetic exactly."""
    gt = GroundTruth(load_scenario("paper_sim"))
    rng = np.random.default_rng(3)
    sx, sy = gt.scenario.size
    pts = rng.uniform([-1.0, -1.0], [sx + 1.0, sy + 1.0], (3000, 2))
    pts[:100] = np.round(pts[:100], 1)  # on cell borders and diagonals
    fast = [gt.height_at(float(x), float(y)) for x, y in pts]
    ref = gt.height_at(pts[:, 0], pts[:, 1])
    assert any(h != 0.0 for h in fast)
    np.testing.assert_array_equal(np.array(fast), ref)


def test_a_world_built_from_the_cached_meshes_walks_as_a_fresh_one():
    """Worlds of one scenario share their mesh lists and textures (issue 22): the second world
    holds the same bodies and the robot walks in it exactly as in a world built from scratch."""
    from envs.session import Go2Session, SessionConfig
    from envs.world import terrain

    scn = load_scenario("quick")

    def walk(world):
        s = Go2Session(scn, SessionConfig(camera=None), world=world)
        s.reset()
        s.set_command(0.5, 0.0, 0.3)
        for _ in range(150):
            s.tick()
        st = s.state
        out = np.concatenate([st.base_pos, st.base_quat, st.q, st.dq])
        s.close()
        return out

    terrain._MESHES.clear()
    fresh = build_world(scn)
    meshes = terrain._terrain_meshes(scn, fresh.ground_truth, terrain.TerrainConfig())
    cached = build_world(scn)
    assert terrain._terrain_meshes(scn, cached.ground_truth, terrain.TerrainConfig()) is meshes
    assert len(terrain._MESHES) == 1
    for b_fresh, b_cached in zip(sorted(fresh.body_surface), sorted(cached.body_surface)):
        v1 = p.getMeshData(b_fresh, physicsClientId=fresh.client_id)
        v2 = p.getMeshData(b_cached, physicsClientId=cached.client_id)
        assert v1 == v2 and fresh.body_surface[b_fresh] == cached.body_surface[b_cached]
    assert not cached.textures[scn.default_surface].flags.writeable
    a = walk(cached)
    terrain._MESHES.clear()
    assert np.array_equal(a, walk(build_world(scn)))
    fresh.close()


def test_a_wall_on_a_ramp_stands_on_the_ground():
    """A wall's bottom is the lowest ground under it and its top ``height`` above the highest:
    placed on the highest corner, it floated above the ramp's low side (found in review)."""
    scn = parse_scenario(
        {
            "name": "w",
            "size": [8, 4],
            "default_surface": "f",
            "surfaces": {"f": {"friction": 1.0, "favorable": True}},
            "elevation": [{"kind": "ramp", "rect": [2, 0, 4, 4], "rise": 0.12, "axis": "x"}],
            "walls": [{"rect": [2.0, 1.0, 4.0, 2.0], "height": 0.5}],
            "start": [1, 3, 0],
            "goal": [7, 3, 0],
        }
    )
    w = build_world(scn)
    try:
        for x in (2.05, 3.0, 3.95):
            g = float(w.ground_truth.height_at(x, 1.5))
            up = p.rayTest([x, 1.5, g + 0.001], [x, 1.5, g + 1.0], physicsClientId=w.client_id)[0]
            down = p.rayTest([x, 1.5, 2.0], [x, 1.5, g + 0.001], physicsClientId=w.client_id)[0]
            assert up[0] == -1, x  # no gap under the wall: the ray starts inside it
            assert down[3][2] == pytest.approx(0.12 + 0.5, abs=1e-3), x  # its top: 0.5 above the highest ground
    finally:
        w.close()


def test_building_a_world_leaves_no_texture_folder(tmp_path, monkeypatch):
    """The texture PNGs live only while PyBullet loads them: an interrupted run used to leave a
    go2trav_tex_* folder in TMPDIR for every world it had built."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    w = build_world(load_scenario("quick"))
    try:
        assert list(tmp_path.iterdir()) == []
        assert w.textures  # the images stay in memory, for the map's texture rasters
    finally:
        w.close()
