"""Grid map: moment aggregation, EMA, re-centring, fusion, configuration, global map, npz."""

from __future__ import annotations

import numpy as np
import pytest

from traversability.mapping.global_map import GlobalTraversabilityMap
from traversability.mapping.gridmap import (
    INDICATORS,
    LAYER_NAMES,
    W_REAL,
    W_SIM,
    GridMapConfig,
    TraversabilityGridMap,
    fuse_tau,
)

P = len(INDICATORS)


def _square(cx, cy, half, angle=0.0):
    c, s = np.cos(angle), np.sin(angle)
    pts = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    return pts @ np.array([[c, s], [-s, c]]) + [cx, cy]


def _contains(quad, p):
    cross = [
        (quad[(e + 1) % 4][0] - quad[e][0]) * (p[1] - quad[e][1])
        - (quad[(e + 1) % 4][1] - quad[e][1]) * (p[0] - quad[e][0])
        for e in range(4)
    ]
    return all(x > 0 for x in cross) or all(x < 0 for x in cross)


def test_moment_aggregation_equals_brute_force():
    rng = np.random.default_rng(0)
    m = TraversabilityGridMap(GridMapConfig(size_m=3.0), center_xy=(0.0, 0.0))
    n = 25
    quads = np.stack(
        [_square(*rng.uniform(-1.0, 1.0, 2), rng.uniform(0.15, 0.5), rng.uniform(0, np.pi)) for _ in range(n)]
    )
    mu = rng.uniform(0, 1, (n, P))
    var = rng.uniform(0, 0.05, (n, P))
    m.integrate_frame(quads, mu, var, stamp_s=1.0)
    nx, ny = m.shape
    ox, oy = m.origin_xy
    exp_mean = np.full((P, nx, ny), np.nan)
    exp_var = np.full((P, nx, ny), np.nan)
    for ix in range(nx):
        for iy in range(ny):
            centre = (ox + (ix + 0.5) * 0.1, oy + (iy + 0.5) * 0.1)
            js = [j for j in range(n) if _contains(quads[j], centre)]
            if js:
                mb = mu[js].mean(axis=0)
                exp_mean[:, ix, iy] = mb
                exp_var[:, ix, iy] = (var[js] + mu[js] ** 2).mean(axis=0) - mb**2
    assert np.isfinite(exp_mean).any() and (~np.isfinite(exp_mean)).any()
    for k, p in enumerate(INDICATORS):
        np.testing.assert_allclose(m.layer(f"mean_{p}"), exp_mean[k], atol=1e-12, equal_nan=True)
        np.testing.assert_allclose(m.layer(f"var_{p}"), exp_var[k], atol=1e-12, equal_nan=True)
    assert np.array_equal(m.layer("count") > 0, np.isfinite(exp_mean[0]))


def test_ema_follows_alpha_and_first_observation_initialises():
    a = 0.05
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0, ema_alpha=a, temporal="ema"))
    quad = _square(0.05, 0.05, 0.04)[None]  # inside one cell
    other = _square(0.55, 0.55, 0.04)[None]
    obs = [
        (np.full((1, P), 0.2), np.full((1, P), 0.01)),
        (np.full((1, P), 0.9), np.full((1, P), 0.04)),
        (np.full((1, P), 0.5), np.full((1, P), 0.0)),
    ]
    mean = var = None
    for t, (mu, v) in enumerate(obs):
        m.integrate_frame(quad, mu, v, stamp_s=10.0 + t)
        if mean is None:
            mean, var = mu[0, 0], v[0, 0]
        else:
            s = (1 - a) * (var + mean**2) + a * (v[0, 0] + mu[0, 0] ** 2)
            mean = (1 - a) * mean + a * mu[0, 0]
            var = s - mean**2
        if t == 1:  # a cell first seen now starts at its observation, not at a blend
            m.integrate_frame(other, mu, v, stamp_s=11.0)
    ix, iy, _ = m.cell_of(np.array([0.05, 0.05]))
    jx, jy, _ = m.cell_of(np.array([0.55, 0.55]))
    for p in INDICATORS:
        assert m.layer(f"mean_{p}")[ix, iy] == pytest.approx(mean, abs=1e-12)
        assert m.layer(f"var_{p}")[ix, iy] == pytest.approx(var, abs=1e-12)
        assert m.layer(f"mean_{p}")[jx, jy] == pytest.approx(0.9, abs=1e-12)
    assert m.layer("count")[ix, iy] == 3 and m.layer("count")[jx, jy] == 1
    assert m.layer("last_seen_s")[ix, iy] == 12.0


def _filled_map(rng, center=(0.0, 0.0)):
    m = TraversabilityGridMap(GridMapConfig(size_m=4.0), center_xy=center)
    ox, oy = m.origin_xy
    n = 60
    quads = np.stack([_square(ox + rng.uniform(0, 4), oy + rng.uniform(0, 4), rng.uniform(0.1, 0.4)) for _ in range(n)])
    m.integrate_frame(quads, rng.uniform(0, 1, (n, P)), rng.uniform(0, 0.02, (n, P)), 3.0)
    return m


def test_recenter_preserves_every_overlapping_value():
    rng = np.random.default_rng(1)
    m = _filled_map(rng)
    before, o0 = m.layers, m.origin_xy
    dx, dy = m.recenter(1.23, -0.71)
    assert (dx, dy) == (12, -8)
    np.testing.assert_allclose(m.origin_xy, o0 + 0.1 * np.array([dx, dy]))
    ix, iy, inside = m.cell_of(np.array([1.23, -0.71]))
    assert inside and (ix, iy) == (20, 20)  # the robot sits in the central cell
    after = m.layers
    nx, ny = m.shape
    kept = 0
    for name in LAYER_NAMES:
        for i in range(nx):
            for j in range(ny):
                oi, oj = i + dx, j + dy
                if 0 <= oi < nx and 0 <= oj < ny:
                    a, b = after[name][i, j], before[name][oi, oj]
                    assert a == b or (np.isnan(a) and np.isnan(b))
                    kept += np.isfinite(b)
                else:
                    assert np.isnan(after[name][i, j]) or (name == "count" and after[name][i, j] == 0)
    assert kept > 0
    assert m.recenter(1.23, -0.71) == (0, 0)
    m.recenter(100.0, 100.0)  # no overlap: everything unknown
    assert not m.observed.any() and np.isnan(m.tau()).all()


def test_unknown_stays_nan_through_fusion_and_is_not_lethal():
    rng = np.random.default_rng(2)
    m = _filled_map(rng)
    unknown = ~m.observed
    assert unknown.any() and (~unknown).any()
    for w, lam in [(None, None), (W_REAL, None), (None, 1.0), ((0, 0, 0, 0, 1), 0.0)]:
        t = m.tau(w, lam)
        assert np.array_equal(np.isnan(t), unknown)
    assert not m.lethal_mask(threshold=1.0)[unknown].any()
    assert m.lethal_mask(threshold=1.0)[~unknown].all()
    assert not m.lethal_mask(threshold=0.0).any()


def test_changing_weights_changes_tau_but_not_the_layers():
    rng = np.random.default_rng(3)
    m = _filled_map(rng)
    layers = m.layers
    t_default = m.tau()
    t_real = m.tau(weights=W_REAL)
    t_lam = m.tau(fusion_lambda=2.0)
    seen = m.observed
    assert np.abs(t_real - t_default)[seen].max() > 1e-3
    assert np.abs(t_lam - t_default)[seen].max() > 1e-3
    for name, arr in m.layers.items():
        np.testing.assert_array_equal(arr, layers[name])
    means = np.stack([layers[f"mean_{p}"] for p in INDICATORS])
    vars_ = np.stack([layers[f"var_{p}"] for p in INDICATORS])
    w = np.asarray(W_REAL)
    expected = np.clip(np.tensordot(w, means - 0.15 * np.sqrt(vars_), axes=1) / w.sum(), 0, 1)
    np.testing.assert_allclose(t_real, expected, equal_nan=True, atol=1e-12)
    np.testing.assert_allclose(m.tau(weights=W_SIM, fusion_lambda=0.15), t_default, equal_nan=True)
    by_name = m.tau(weights={"planar_slip_m": 1.0})
    np.testing.assert_allclose(by_name, m.tau(weights=(1, 0, 0, 0, 0)), equal_nan=True)


def test_fuse_tau_formula_clip_and_inactive_properties():
    means = np.array([0.8, np.nan, 0.4, np.nan, np.nan])
    variances = np.array([0.04, np.nan, 0.01, np.nan, np.nan])
    assert float(fuse_tau(means, variances, W_SIM, 0.15)) == pytest.approx(0.5775)
    assert np.isnan(fuse_tau(means, variances, W_REAL, 0.15))
    assert float(fuse_tau(np.full(5, 1.4), np.zeros(5))) == 1.0
    assert float(fuse_tau(np.full(5, 0.01), np.full(5, 1.0))) == 0.0
    per_patch = fuse_tau(np.full((7, 5), 0.5), np.zeros((7, 5)), axis=1)
    assert per_patch.shape == (7,)
    with pytest.raises(ValueError, match="weights"):
        fuse_tau(means, variances, (0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match="fusion_lambda"):
        fuse_tau(means, variances, W_SIM, -1.0)


def test_config_defaults_dict_yaml_and_errors(tmp_path):
    c = GridMapConfig()
    assert (c.size_m, c.resolution_m, c.ema_alpha, c.fusion_lambda, c.weights) == (
        15.0,
        0.1,
        0.05,
        0.15,
        W_SIM,
    ) and c.cells == 150
    assert TraversabilityGridMap(c).shape == (150, 150)
    with pytest.raises(ValueError, match="alpah"):
        GridMapConfig.from_dict({"alpah": 0.1})
    y = tmp_path / "map.yaml"
    y.write_text("size_m: 10.0\nweights: [0.4, 0.05, 0.1, 0.05, 0.3]\nlethal_tau: 0.2\n")
    c2 = GridMapConfig.from_yaml(y)
    assert c2.weights == W_REAL and c2.cells == 100 and c2.lethal_tau == 0.2
    assert GridMapConfig.from_dict(c2.to_dict()) == c2
    for bad in [{"size_m": 15.05}, {"ema_alpha": 0.0}, {"weights": [1, 0, 0]}, {"lethal_tau": 2}]:
        with pytest.raises(ValueError, match=next(iter(bad))):
            GridMapConfig.from_dict(bad)
    with pytest.raises(ValueError, match="unknown property"):
        GridMapConfig(weights={"slip": 1.0})


def test_integrate_frame_arguments_and_skipped_patches():
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0))
    quads = np.stack([_square(0.0, 0.0, 0.2), _square(0.5, 0.5, 0.2), _square(-0.5, -0.5, 0.2)])
    mu, var = np.full((3, P), 0.5), np.full((3, P), 0.01)
    mu[1, 2] = np.nan
    assert (
        m.integrate_frame(
            np.concatenate([quads, np.zeros((3, 4, 1))], axis=2), mu, var, 0.0, valid=np.array([True, True, False])
        )
        == 16
    )
    ix, iy, _ = m.cell_of(np.array([[0.5, 0.5], [-0.5, -0.5], [0.05, 0.05]]))
    assert list(m.observed[ix, iy]) == [False, False, True]
    with pytest.raises(ValueError, match="corners_xy"):
        m.integrate_frame(quads[:, :3], mu, var, 0.0)
    with pytest.raises(ValueError, match="score_mean"):
        m.integrate_frame(quads, mu[:, :4], var, 0.0)
    with pytest.raises(ValueError, match="negative"):
        m.integrate_frame(quads, np.full((3, P), 0.5), -var, 0.0)
    with pytest.raises(ValueError, match="valid"):
        m.integrate_frame(quads, mu, var, 0.0, valid=np.ones(2, bool))
    with pytest.raises(KeyError, match="mean_slip"):
        m.layer("mean_slip")


def test_global_map_keeps_cells_that_left_the_window(tmp_path):
    local = TraversabilityGridMap(GridMapConfig(size_m=2.0), center_xy=(3.0, 3.0))
    g = GlobalTraversabilityMap((0.0, 0.0), (10.0, 6.0))
    assert g.shape == (100, 60)
    local.integrate_frame(_square(3.05, 3.05, 0.04)[None], np.full((1, P), 0.7), np.full((1, P), 0.01), 1.0)
    assert g.absorb(local) == 1
    local.recenter(8.0, 3.0)  # the observed cell leaves the window
    local.integrate_frame(_square(8.05, 3.05, 0.04)[None], np.full((1, P), 0.2), np.zeros((1, P)), 2.0)
    assert g.absorb(local) == 1
    t = g.tau()
    assert t[30, 30] == pytest.approx(fuse_tau(np.full(5, 0.7), np.full(5, 0.01)))
    assert t[80, 30] == pytest.approx(0.2)
    assert np.isfinite(t).sum() == 2
    assert g.layer("last_seen_s")[30, 30] == 1.0
    path = g.save_npz(tmp_path / "global.npz")
    g2 = GlobalTraversabilityMap.load_npz(path)
    np.testing.assert_array_equal(g2.tau(), t)
    np.testing.assert_array_equal(g2.origin_xy, g.origin_xy)
    with pytest.raises(ValueError, match="lattice"):
        GlobalTraversabilityMap((0.05, 0.0), (10.0, 6.0)).absorb(local)


def test_npz_roundtrip_has_every_layer(tmp_path):
    rng = np.random.default_rng(4)
    m = _filled_map(rng, center=(1.0, 2.0))
    path = m.save_npz(tmp_path / "local.npz")
    with np.load(path) as z:
        assert set(LAYER_NAMES) | {"tau", "origin_xy", "resolution_m", "lethal"} <= set(z.files)
        assert z["lethal"].dtype == bool
        np.testing.assert_array_equal(z["lethal"], m.lethal_mask())
    m2 = TraversabilityGridMap.load_npz(path)
    assert m2.shape == m.shape and m2.config == m.config
    np.testing.assert_array_equal(m2.origin_xy, m.origin_xy)
    for name, arr in m.layers.items():
        np.testing.assert_array_equal(m2.layer(name), arr)
