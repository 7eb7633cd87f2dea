"""Table I metrics: MAE, R^2, C80, NLL, standardised MAE."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import stats

from traversability.learning import metrics
from traversability.learning.regressor import Prediction, nig_nll


def _prediction(n, rng, nu=1.0, alpha=3.0, beta=2.0, mean=0.0):
    shape = (n, 5)
    g = np.full(shape, mean)
    nu, a, b = np.full(shape, nu), np.full(shape, alpha), np.full(shape, beta)
    return Prediction(
        mean=g, var_aleatoric=b / (a - 1), var_epistemic=b / (nu * (a - 1)), gamma=g, nu=nu, alpha=a, beta=b
    )


def test_mae_r2_and_confidence_mask():
    y = np.array([1.0, 2.0, 3.0, 100.0])
    m = np.array([1.5, 2.0, 2.5, 0.0])
    c = np.array([1.0, 0.5, 1.0, 0.0])
    assert metrics.mae(y, m, c) == pytest.approx(1.0 / 3.0)
    assert metrics.r2(y[:3], y[:3]) == 1.0
    assert metrics.r2(y, m, c) == pytest.approx(1 - 0.5 / 2.0)
    assert metrics.standardised_mae(y, m, 2.0, c) == pytest.approx(1.0 / 6.0)
    assert np.isnan(metrics.mae(y, m, np.zeros(4)))


def test_c80_of_samples_drawn_from_the_predictive_t_is_80():
    rng = np.random.default_rng(0)
    p = _prediction(20000, rng)
    y = p.mean + p.scale * rng.standard_t(p.dof)
    cov = metrics.coverage(y[:, 0], p.mean[:, 0], p.scale[:, 0], p.dof[:, 0], 0.8)
    assert cov == pytest.approx(80.0, abs=1.0)
    # twice too wide a spread in the data: far fewer inside
    assert metrics.coverage(2 * y[:, 0], p.mean[:, 0], p.scale[:, 0], p.dof[:, 0], 0.8) < 60
    curve = metrics.reliability_curve(p, y, np.ones_like(y))
    np.testing.assert_allclose(curve["planar_slip_m"], curve["nominal"], atol=1.5)


def test_mean_nll_matches_torch_and_scipy():
    rng = np.random.default_rng(2)
    y, g = rng.normal(size=50), rng.normal(size=50)
    nu, a, b = rng.uniform(0.1, 3, 50), rng.uniform(1.1, 5, 50), rng.uniform(0.1, 3, 50)
    ref = nig_nll(*(torch.from_numpy(v) for v in (y, g, nu, a, b))).numpy()
    np.testing.assert_allclose(metrics.nig_nll_np(y, g, nu, a, b), ref, rtol=1e-10)
    c = rng.uniform(0, 1, 50)
    assert metrics.mean_nll(y, g, nu, a, b, c) == pytest.approx(np.sum(c * ref) / c.sum())


def test_evaluate_reports_standardised_nll():
    rng = np.random.default_rng(3)
    p = _prediction(3000, rng, mean=5.0, beta=2.0 * 100.0)  # physical std 10
    y = p.mean + p.scale * rng.standard_t(p.dof)
    out = metrics.evaluate(p, y, np.ones_like(y), y_mean=[5.0] * 5, y_std=[10.0] * 5)
    scale = p.scale[0, 0]
    phys = -stats.t.logpdf(y[:, 0], df=p.dof[0, 0], loc=5.0, scale=scale).mean()
    assert out["planar_slip_m"]["nll"] == pytest.approx(phys - np.log(10.0), rel=1e-9)
    assert set(out["traction_index"]) == {"mae", "r2", "c80", "nll", "smae", "n"}
    assert out["traction_index"]["n"] == 3000


def test_nll_contributions_split_the_gate_objective_by_indicator():
    from traversability.learning.regressor import RegressorConfig, TraversabilityModel

    rng = np.random.default_rng(3)
    X = rng.normal(size=(200, 16)).astype(np.float32)
    Y = rng.normal(size=(200, 5)) * [0.01, 5.0, 0.03, 0.2, 300.0] + [0.01, 50.0, 0.1, 0.7, 700.0]
    C = rng.uniform(0.0, 1.0, (200, 5))
    C[::7, 2] = 0.0  # entries without confidence count nowhere
    Y[::7, 2] = np.nan
    m = TraversabilityModel.from_training_data(X, Y, C, config=RegressorConfig(input_dim=16), seed=0)
    shares = metrics.nll_contributions(m, X, Y, C)
    assert shares.shape == (5,)
    assert shares.sum() == pytest.approx(m.nll(X, Y, C), rel=1e-5)
    # a change confined to one indicator's targets moves only that indicator's share
    Y2 = Y.copy()
    Y2[:, 3] += 0.5
    moved = metrics.nll_contributions(m, X, Y2, C) - shares
    assert moved[3] > 0 and np.allclose(np.delete(moved, 3), 0.0)
