"""Costmap from tau: cost 1 - tau, unknown at a configurable cost, lethal cells, oriented footprint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.costmap import Costmap, CostmapConfig


def test_cost_is_one_minus_tau_unknown_and_lethal():
    tau = np.array([[1.0, 0.25, np.nan], [0.01, 0.6, 0.9]])
    lethal = np.zeros_like(tau, dtype=bool)
    lethal[1, 2] = True
    cm = Costmap.from_tau(tau, (0.0, 0.0), 1.0, CostmapConfig(unknown_cost=0.3, lethal_tau=0.05), lethal=lethal)
    assert cm.cost[0, 0] == 0.0 and cm.cost[0, 1] == pytest.approx(0.75) and cm.cost[1, 1] == pytest.approx(0.4)
    assert cm.cost[0, 2] == pytest.approx(0.3)  # unknown: configured cost, not lethal
    assert not cm.lethal[0, 2]
    assert cm.lethal[1, 0]  # tau below the threshold
    assert cm.lethal[1, 2]  # marked lethal
    assert cm.cost_at(1.5, 0.5) == math.inf and cm.cost_at(-0.1, 0.5) == math.inf  # lethal, off the map
    assert cm.cost_at(0.5, 1.5) == pytest.approx(0.75)  # [ix, iy] indexing: x picks the row


def test_default_unknown_cost_is_half():
    cm = Costmap.from_tau(np.full((3, 3), np.nan), (0, 0), 0.1)
    assert np.all(cm.cost == 0.5) and not cm.lethal.any()


def test_bad_inputs_are_refused_by_name():
    with pytest.raises(ValueError, match="unknown key"):
        CostmapConfig.from_dict({"unknown_cots": 0.5})
    with pytest.raises(ValueError, match="tau must lie"):
        Costmap.from_tau(np.array([[1.5]]), (0, 0), 0.1)
    for inf in (-np.inf, np.inf):  # was taken for unknown ground (cost 0.5), -inf the worst included
        with pytest.raises(ValueError, match="tau must lie"):
            Costmap.from_tau(np.array([[0.5, inf]]), (0, 0), 0.1)
    with pytest.raises(ValueError, match="footprint_padding_m"):
        CostmapConfig(footprint_padding_m=float("nan"))
    with pytest.raises(ValueError, match="lethal mask"):
        Costmap.from_tau(np.ones((2, 2)), (0, 0), 0.1, lethal=np.zeros((3, 2), bool))
    with pytest.raises(ValueError, match="resolution_m"):
        Costmap.from_tau(np.ones((2, 2)), (0, 0), 0.0)


def test_load_npz_round_trip_and_missing_key(tmp_path):
    tau = np.random.default_rng(0).uniform(0.1, 1, (5, 4))
    tau[2, 2] = np.nan
    lethal = np.zeros((5, 4), bool)
    lethal[0, 0] = True
    np.savez(tmp_path / "m.npz", tau=tau, origin_xy=np.array([-1.0, 2.0]), resolution_m=0.2, lethal=lethal)
    cm = Costmap.load_npz(tmp_path / "m.npz")
    assert cm.shape == (5, 4) and cm.resolution_m == pytest.approx(0.2)
    assert np.allclose(cm.origin_xy, [-1, 2]) and cm.lethal[0, 0] and cm.cost[2, 2] == 0.5
    np.savez(tmp_path / "bad.npz", tau=tau, resolution_m=0.2)
    with pytest.raises(ValueError, match="origin_xy"):
        Costmap.load_npz(tmp_path / "bad.npz")


def _rect_hits_lethal(cm: Costmap, x: float, y: float, yaw: float) -> bool:
    """Brute force: does the (unpadded) footprint rectangle cover a lethal cell or leave the map?"""
    L, W = cm.config.footprint_length_m, cm.config.footprint_width_m
    u, v = np.meshgrid(np.linspace(-L / 2, L / 2, 41), np.linspace(-W / 2, W / 2, 21), indexing="ij")
    px = x + math.cos(yaw) * u - math.sin(yaw) * v
    py = y + math.sin(yaw) * u + math.cos(yaw) * v
    return bool(np.any(np.isinf(cm.cost_at(px.ravel(), py.ravel()))))


def test_oriented_footprint_is_conservative_and_oriented():
    rng = np.random.default_rng(3)
    lethal = rng.uniform(size=(40, 30)) < 0.02
    cm = Costmap.from_tau(np.ones((40, 30)), (0.0, 0.0), 0.1, lethal=lethal)
    n = 3000
    x, y, yaw = rng.uniform(0, 4, n), rng.uniform(0, 3, n), rng.uniform(-math.pi, math.pi, n)
    fast = cm.pose_lethal(x, y, yaw)
    truth = np.array([_rect_hits_lethal(cm, *p) for p in zip(x, y, yaw)])
    assert np.all(fast[truth]), "a colliding pose was reported free"
    assert 0.3 < truth.sum() / max(fast.sum(), 1) <= 1.0  # conservative, but not absurdly so
    # one lethal cell 0.3 m ahead: colliding when facing it, free when turned across it
    one = np.zeros((40, 30), bool)
    one[23, 15] = True
    cm1 = Costmap.from_tau(np.ones((40, 30)), (0.0, 0.0), 0.1, lethal=one)
    assert cm1.pose_lethal(2.05, 1.55, 0.0)
    assert not cm1.pose_lethal(2.05, 1.55, math.pi / 2)


def test_world_bounds_are_lethal_for_the_footprint():
    cm = Costmap.from_tau(np.ones((50, 50)), (0.0, 0.0), 0.1)
    assert cm.pose_lethal(0.2, 2.5, 0.0)  # the body sticks out over x < 0
    assert not cm.pose_lethal(0.2, 2.5, math.pi / 2)  # turned, it fits (half width 0.155 + half cell)
    assert cm.pose_lethal(-0.5, 2.5, 0.0) and cm.pose_lethal(2.5, 5.01, 0.0)
    point = Costmap.from_tau(np.ones((50, 50)), (0.0, 0.0), 0.1, CostmapConfig(use_footprint=False))
    assert not point.pose_lethal(0.05, 0.05, 0.0)


def test_cost_inflation_spreads_the_highest_cost():
    tau = np.ones((21, 21))
    tau[10, 10] = 0.2
    tau[0, 0] = 0.0  # lethal: not spread as cost
    cm = Costmap.from_tau(tau, (0, 0), 0.1, CostmapConfig(cost_inflation_m=0.2))
    assert cm.cost[10, 12] == pytest.approx(0.8) and cm.cost[12, 10] == pytest.approx(0.8)
    assert cm.cost[12, 12] == 0.0 and cm.cost[10, 13] == 0.0  # a disc of radius 2 cells
    assert cm.lethal[0, 0] and cm.cost[1, 1] == 0.0
    assert Costmap.from_tau(tau, (0, 0), 0.1).cost[10, 12] == 0.0  # default: centre cell only
