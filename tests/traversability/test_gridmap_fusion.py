"""Temporal fusion modes of the map: the paper's EMA, or means weighted by epistemic variance and distance."""

from __future__ import annotations

import numpy as np
import pytest

from traversability.mapping.gridmap import INDICATORS, TEMPORAL_MODES, GridMapConfig, TraversabilityGridMap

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


def test_temporal_mode_is_checked_and_the_flags_offer_the_same_modes():
    from scripts.map_cmd import DEFAULT_FUSION, FUSION_CHOICES

    with pytest.raises(ValueError, match="GridMapConfig.temporal"):
        GridMapConfig(temporal="median")
    with pytest.raises(ValueError, match="GridMapConfig.distance_scale_m"):
        GridMapConfig(distance_scale_m=0)
    assert FUSION_CHOICES == TEMPORAL_MODES and DEFAULT_FUSION == GridMapConfig().temporal


@pytest.mark.parametrize("command", ["map", "trials"])
def test_fusion_and_paper_flags_set_the_tree(command):
    from scripts import config as xc
    from scripts.cli import build_parser
    from scripts.map_cmd import CONFIG_BINDINGS as MAP_BINDINGS
    from scripts.trials import CONFIG_BINDINGS as TRIALS_BINDINGS

    bindings = {"map": MAP_BINDINGS, "trials": TRIALS_BINDINGS}[command]
    extra = ["--model", "m.pt", "--minutes", "1"] if command == "map" else []
    parser = build_parser(command)
    sub = parser._subparsers._group_actions[0].choices[command]
    for flags, want in ((["--fusion", "variance"], "variance"), (["--paper"], "ema"), ([], "ema")):
        argv = [*extra, *flags, "--out", "x"]
        args = parser.parse_args([command, *argv])
        exp = xc.resolve(args, bindings, xc.explicit_dests(sub, argv), {})
        assert exp.map.temporal == want
    file_tree = {"map": {"temporal": "distance"}}  # the experiment YAML sets it too
    args = parser.parse_args([command, *extra, "--out", "x"])
    assert xc.resolve(args, bindings, set(), file_tree).map.temporal == "distance"
