"""Evidential regressor: NIG NLL, loss, uncertainties, checkpoint (paper Sec. III-C)."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from scipy import stats

from traversability.contacts.indicators import INDICATORS
from traversability.learning.regressor import (
    EvidentialRegressor,
    RegressorConfig,
    TraversabilityModel,
    evidential_loss,
    nig_nll,
)

torch.set_num_threads(1)


def _random_params(rng, n):
    gamma = rng.normal(0, 2, n)
    nu = np.exp(rng.uniform(-4, 4, n))
    alpha = 1 + np.exp(rng.uniform(-4, 4, n))
    beta = np.exp(rng.uniform(-4, 4, n))
    y = gamma + rng.normal(0, 3, n)
    return y, gamma, nu, alpha, beta


def test_nig_nll_equals_student_t_log_density():
    rng = np.random.default_rng(0)
    y, g, nu, a, b = _random_params(rng, 2000)
    ours = nig_nll(*(torch.from_numpy(v) for v in (y, g, nu, a, b))).numpy()
    scale = np.sqrt(b * (1 + nu) / (nu * a))
    ref = -stats.t.logpdf(y, df=2 * a, loc=g, scale=scale)
    np.testing.assert_allclose(ours, ref, atol=1e-5, rtol=0)


def test_nig_nll_gradients_finite_for_extreme_parameters():
    vals = {
        "nu": [1e-6, 1e-3, 1.0, 1e4, 1e6],
        "alpha": [1 + 1e-6, 1.01, 10.0, 1e4, 1e6],
        "beta": [1e-6, 1e-3, 1.0, 1e3, 1e6],
        "r": [0.0, 1e-3, 1.0, 1e2, 1e4],
    }
    grid = np.array(np.meshgrid(*vals.values(), indexing="ij")).reshape(4, -1)
    for dtype in (torch.float32, torch.float64):
        nu, a, b, r = (torch.tensor(v, dtype=dtype, requires_grad=True) for v in grid)
        gamma = torch.zeros_like(r, requires_grad=True)
        loss = nig_nll(r, gamma, nu, a, b)
        assert torch.isfinite(loss).all(), dtype
        loss.sum().backward()
        for t in (gamma, nu, a, b):
            assert torch.isfinite(t.grad).all(), dtype


def test_forward_shapes_and_constraints():
    net = EvidentialRegressor(seed=0)
    x = torch.randn(7, 384) * 50
    gamma, nu, alpha, beta = net(x)
    for t in (gamma, nu, alpha, beta):
        assert t.shape == (7, 5)
    assert (nu > 0).all() and (alpha > 1).all() and (beta > 0).all()
    with pytest.raises(ValueError, match="384"):
        net(torch.randn(3, 100))


def test_folded_input_scaler_matches_standardised_forward():
    net = EvidentialRegressor(seed=2)
    x = torch.randn(9, 384) * 3 + 1
    mean, inv_std = torch.rand(384), torch.rand(384) + 0.5
    for a, b in zip(net.forward_unscaled(x, mean, inv_std), net((x - mean) * inv_std)):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-4)


def test_heads_are_independent():
    net = EvidentialRegressor(seed=1)
    x = torch.randn(4, 384)
    before = [p.detach().clone() for p in net(x)]
    with torch.no_grad():
        net.head_w2[2].mul_(3.0)
        net.head_b1[2].add_(1.0)
    after = net(x)
    for h in range(5):
        same = all(torch.equal(b[:, h], a[:, h]) for b, a in zip(before, after))
        assert same == (h != 2)


def test_zero_confidence_contributes_nothing_to_loss_or_gradient():
    torch.manual_seed(0)
    net = EvidentialRegressor(seed=3)
    x = torch.randn(16, 384)
    y = torch.randn(16, 5)
    c = torch.rand(16, 5)
    c[3, :] = 0.0
    c[:, 4] = 0.0
    y_bad = y.clone()
    y_bad[3, :] = 1e6
    y_bad[5, 4] = float("nan")

    def loss_and_grad(yy):
        net.zero_grad()
        loss = evidential_loss(net(x), yy, c)
        loss.backward()
        return float(loss.detach()), [p.grad.clone() for p in net.parameters()]

    l0, g0 = loss_and_grad(y)
    l1, g1 = loss_and_grad(y_bad)
    assert np.isfinite(l1) and l0 == pytest.approx(l1, abs=1e-6)
    for a, b in zip(g0, g1):
        assert torch.isfinite(b).all()
        torch.testing.assert_close(a, b)
    # the head whose confidences are all zero receives no gradient at all
    names = [n for n, _ in net.named_parameters()]
    for name in ("head_w1", "head_b1", "head_w2", "head_b2"):
        grad = g1[names.index(name)]
        assert torch.count_nonzero(grad[4]) == 0 and torch.count_nonzero(grad[:4]) > 0


def test_loss_is_confidence_weighted_mean():
    g, nu, a, b = (torch.rand(6, 5) + 0.5 for _ in range(4))
    a = a + 1
    y = torch.randn(6, 5)
    c = torch.rand(6, 5)
    ell = nig_nll(y, g, nu, a, b) + 0.01 * torch.abs(y - g) * (2 * nu + a)
    expected = (c * ell).sum() / c.sum()
    torch.testing.assert_close(evidential_loss((g, nu, a, b), y, c, lambda_e=0.01), expected)
    assert float(evidential_loss((g, nu, a, b), y, torch.zeros_like(c))) == 0.0


def _model(seed=0, n=200, dim=384):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, dim)).astype(np.float32)
    Y = rng.normal(size=(n, 5)) * [0.01, 50, 0.3, 1.0, 300] + [0.02, 100, 0.5, 2.0, 500]
    C = np.ones_like(Y)
    m = TraversabilityModel.from_training_data(X, Y, C, RegressorConfig(input_dim=dim), seed=seed)
    m.set_score_reference(X)
    return m, X, Y, C


def test_prediction_units_and_uncertainty_formulas():
    m, X, Y, C = _model()
    p = m.predict(X[:20])
    g, nu, a, b = m.predict_standardised(X[:20])
    s = m.y_scaler.std
    np.testing.assert_allclose(p.mean, g * s + m.y_scaler.mean)
    np.testing.assert_allclose(p.var_aleatoric, b / (a - 1) * s**2)
    np.testing.assert_allclose(p.var_epistemic, b / (nu * (a - 1)) * s**2)
    np.testing.assert_allclose(p.scale**2, b * (1 + nu) / (nu * a) * s**2)
    lo, hi = p.interval(0.8)
    assert np.all(lo < p.mean) and np.all(p.mean < hi)
    mean, var = m.predict_scores(X[:20])
    assert mean.shape == var.shape == (20, 5)
    assert np.all((mean >= 0) & (mean <= 1)) and np.all(var > 0)


def test_model_nll_matches_loss_in_standardised_units():
    m, X, Y, C = _model()
    C = C * np.random.default_rng(1).uniform(0, 1, C.shape)
    g, nu, a, b = (torch.from_numpy(v) for v in m.predict_standardised(X))
    ys = torch.from_numpy(m.y_scaler.transform(Y))
    ref = float((torch.from_numpy(C) * nig_nll(ys, g, nu, a, b)).sum() / C.sum())
    assert m.nll(X, Y, C) == pytest.approx(ref, rel=1e-6)


def test_checkpoint_round_trip_is_identical(tmp_path):
    m, X, Y, C = _model()
    path = m.save(tmp_path / "model.pt")
    m2 = TraversabilityModel.load(path)
    p1, p2 = m.predict(X), m2.predict(X)
    for f in ("mean", "var_aleatoric", "var_epistemic", "gamma", "nu", "alpha", "beta"):
        np.testing.assert_array_equal(getattr(p1, f), getattr(p2, f))
    np.testing.assert_array_equal(m.predict_scores(X)[0], m2.predict_scores(X)[0])
    assert m2.score == m.score and m2.config == m.config
    assert not list(tmp_path.glob("*.tmp"))


def test_checkpoint_with_other_dimensions_is_refused(tmp_path):
    m, *_ = _model(dim=256)
    path = m.save(tmp_path / "small.pt")
    with pytest.raises(ValueError, match=r"input_dim is 256 in the checkpoint but 384"):
        TraversabilityModel.load(path, expected=RegressorConfig())
    # a file whose weights do not fit its own configuration names the weight
    state = m.state_dict()
    state["config"]["input_dim"] = 384
    torch.save(state, tmp_path / "bad.pt")
    with pytest.raises(ValueError, match=r"trunk\.0\.weight.*\(128, 256\)"):
        TraversabilityModel.load(tmp_path / "bad.pt")
    state = m.state_dict()
    state["indicators"] = list(INDICATORS[::-1])
    torch.save(state, tmp_path / "names.pt")
    with pytest.raises(ValueError, match="indicators"):
        TraversabilityModel.load(tmp_path / "names.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pt"):
        TraversabilityModel.load(tmp_path / "junk.pt")


def test_copy_is_independent():
    m, X, *_ = _model()
    c = m.copy()
    with torch.no_grad():
        for p in c.net.parameters():
            p.add_(0.1)
    assert not np.array_equal(m.predict(X[:5]).mean, c.predict(X[:5]).mean)


def test_config_refuses_unknown_keys(tmp_path):
    assert RegressorConfig.from_dict({"input_dim": 64}).input_dim == 64
    with pytest.raises(ValueError, match="hidden_dim"):
        RegressorConfig.from_dict({"hidden_dim": 3})
    (tmp_path / "c.yaml").write_text("trunk_dims: [32, 16]\n")
    assert RegressorConfig.from_yaml(tmp_path / "c.yaml").trunk_dims == (32, 16)
    with pytest.raises(ValueError, match="input_dim"):
        RegressorConfig(input_dim=0)
