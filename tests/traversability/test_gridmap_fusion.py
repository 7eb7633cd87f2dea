"""Temporal fusion modes of the map: the paper's EMA, or means weighted by epistemic variance and distance."""

from __future__ import annotations

import numpy as np
import pytest

from traversability.mapping.gridmap import INDICATORS, GridMapConfig, TraversabilityGridMap

P = len(INDICATORS)
QUAD = np.array([[[0.01, 0.01], [0.09, 0.01], [0.09, 0.09], [0.01, 0.09]]])  # inside cell (0.0, 0.0)


def _run(temporal, obs, **kw):
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0, temporal=temporal, **kw))
    for t, (mu, v, d) in enumerate(obs):
        m.integrate_frame(QUAD, np.full((1, P), mu), np.full((1, P), v), 1.0 + t, distance_m=np.array([d]))
    ix, iy, _ = m.cell_of(np.array([0.05, 0.05]))
    return m.layer("mean_planar_slip_m")[ix, iy], m.layer("var_planar_slip_m")[ix, iy]


FAR_UNSURE = (0.2, 0.1, 6.0)  # seen first, from 6 m, with a large epistemic variance
NEAR_SURE = (0.8, 0.001, 1.0)


def test_ema_lets_the_first_observation_hold_its_share():
    mean, _ = _run("ema", [FAR_UNSURE, NEAR_SURE])
    assert mean == pytest.approx(0.95 * 0.2 + 0.05 * 0.8)


def test_variance_weights_trust_the_confident_observation():
    mean, var = _run("variance", [FAR_UNSURE, NEAR_SURE], var_floor=1e-4)
    w1, w2 = 1 / (0.1 + 1e-4), 1 / (0.001 + 1e-4)
    assert mean == pytest.approx((w1 * 0.2 + w2 * 0.8) / (w1 + w2))
    s = (w1 * (0.1 + 0.04) + w2 * (0.001 + 0.64)) / (w1 + w2)
    assert var == pytest.approx(s - mean**2)


def test_distance_weights_trust_the_near_view_and_ignore_order():
    mean, _ = _run("distance", [FAR_UNSURE, NEAR_SURE], distance_scale_m=2.5)
    w1, w2 = 1 / (1 + (6 / 2.5) ** 2), 1 / (1 + (1 / 2.5) ** 2)
    assert mean == pytest.approx((w1 * 0.2 + w2 * 0.8) / (w1 + w2))
    assert _run("distance", [NEAR_SURE, FAR_UNSURE])[0] == pytest.approx(mean)  # no fixed share for the first
    both, _ = _run("variance_distance", [FAR_UNSURE, NEAR_SURE])
    assert both > mean and both > 0.79


def test_weighted_modes_keep_their_sums_through_a_recentre_and_a_file(tmp_path):
    m = TraversabilityGridMap(GridMapConfig(size_m=2.0, temporal="variance"))
    m.integrate_frame(QUAD, np.full((1, P), 0.2), np.full((1, P), 0.01), 1.0)
    m.recenter(0.3, 0.0)  # three cells: the cell stays inside the window
    m.integrate_frame(QUAD, np.full((1, P), 0.6), np.full((1, P), 0.01), 2.0)
    ix, iy, _ = m.cell_of(np.array([0.05, 0.05]))
    assert m.layer("mean_planar_slip_m")[ix, iy] == pytest.approx(0.4)
    m.save_npz(tmp_path / "m.npz")
    back = TraversabilityGridMap.load_npz(tmp_path / "m.npz")
    assert back.config.temporal == "variance"


def test_temporal_mode_and_distance_scale_are_checked():
    with pytest.raises(ValueError, match="GridMapConfig.temporal"):
        GridMapConfig(temporal="median")
    with pytest.raises(ValueError, match="GridMapConfig.distance_scale_m"):
        GridMapConfig(distance_scale_m=0)
