"""Fitting: calibration and epistemic behaviour on a synthetic problem; reusable train_steps."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from traversability.learning import metrics
from traversability.learning.regressor import TraversabilityModel
from traversability.learning.training import TrainConfig, fit, train_steps

torch.set_num_threads(1)


def heteroscedastic(
    n: int, rng: np.random.Generator, basis: np.ndarray, lo: float = -1.0, hi: float = 1.0, input_noise: float = 0.005
):
    """A 1-D latent t embedded in 384 dims; five smooth targets with noise sd 0.1 + 0.4 |t|."""
    t = rng.uniform(lo, hi, n)
    sd = 0.1 + 0.4 * np.abs(t)
    Y = np.stack([np.sin(1.5 * t), t**2, t, 0.5 * t + np.cos(t), -t], 1) + sd[:, None] * rng.standard_normal((n, 5))
    Z = np.concatenate([t[:, None], input_noise * rng.standard_normal((n, 383))], axis=1)
    return (Z @ basis).astype(np.float32), Y, np.ones_like(Y)


@pytest.fixture(scope="module")
def trained():
    rng = np.random.default_rng(0)
    basis = np.linalg.qr(rng.standard_normal((384, 384)))[0]
    tr, va, te = (heteroscedastic(n, rng, basis) for n in (2000, 400, 2000))
    ood = heteroscedastic(500, rng, basis, 2.0, 3.0)
    model = TraversabilityModel.from_training_data(*tr, seed=0)
    result = fit(model, tr, va, TrainConfig(max_epochs=60, patience=10), seed=0, progress=False)
    return model, result, tr, te, ood, basis


def test_calibrated_coverage_on_heteroscedastic_problem(trained):
    model, result, tr, te, _, basis = trained
    assert 0 < result.best_epoch <= result.epochs_run and np.isfinite(result.best_val_nll)
    report = metrics.evaluate(model.predict(te[0]), te[1], te[2], model.y_scaler.mean, model.y_scaler.std)
    c80 = np.array([v["c80"] for v in report.values()])
    assert 75.0 <= c80.mean() <= 85.0, c80
    assert np.all((c80 >= 70.0) & (c80 <= 90.0)), c80
    assert all(v["r2"] > 0.3 for v in report.values())
    # aleatoric variance follows the noise: larger for |t| near 1 than near 0 on the linear target
    t = np.abs(te[0] @ basis[0])  # X = Z basis with Z[:, 0] = t, basis orthogonal
    ale = model.predict(te[0]).var_aleatoric[:, 2]
    assert np.median(ale[t > 0.7]) > 3 * np.median(ale[t < 0.3])


def test_epistemic_higher_off_distribution(trained):
    model, _, _, te, ood, _ = trained
    s2 = model.y_scaler.std**2
    epi_in = np.median(model.predict(te[0]).var_epistemic / s2, axis=0)
    epi_out = np.median(model.predict(ood[0]).var_epistemic / s2, axis=0)
    # geometric mean over the five heads of the out / in ratio (seeds 0-7 gave 1.7-4.0; a single
    # head may extrapolate its evidence upwards, so this is asserted over heads, not per head)
    assert np.exp(np.mean(np.log(epi_out / epi_in))) > 1.5, epi_out / epi_in


def test_best_epoch_restored_and_scores_referenced(trained):
    model, result, tr, _, _, _ = trained
    best = min(h["val_nll"] for h in result.history)
    assert result.best_val_nll == pytest.approx(best)
    assert model.score is not None
    scores, var = model.predict_scores(tr[0])
    np.testing.assert_allclose(np.mean((scores > 0) & (scores < 1), axis=0), 0.9, atol=0.01)


def test_train_steps_is_seeded_in_place_and_uses_confidences():
    rng = np.random.default_rng(1)
    basis = np.linalg.qr(rng.standard_normal((384, 384)))[0]
    X, Y, C = heteroscedastic(300, rng, basis)
    base = TraversabilityModel.from_training_data(X, Y, C, seed=1)
    a, b = base.copy(), base.copy()
    la = train_steps(a, X, Y, C, steps=20, lr=1e-3, batch_size=32, seed=5)
    lb = train_steps(b, X, Y, C, steps=20, lr=1e-3, batch_size=32, seed=5)
    assert len(la) == 20 and la == lb
    np.testing.assert_array_equal(a.predict(X).mean, b.predict(X).mean)
    assert not np.array_equal(a.predict(X).mean, base.predict(X).mean)
    assert base.nll(X, Y, C) > a.nll(X, Y, C)
    # zero steps change nothing; zero-confidence targets are ignored, whatever their value
    z = base.copy()
    assert train_steps(z, X, Y, C, steps=0) == []
    np.testing.assert_array_equal(z.predict(X).mean, base.predict(X).mean)
    Cz = C.copy()
    Cz[:, 1] = 0.0
    Yz = Y.copy()
    Yz[:, 1] = np.nan
    m1, m2 = base.copy(), base.copy()
    train_steps(m1, X, Y, Cz, steps=5, seed=2)
    train_steps(m2, X, Yz, Cz, steps=5, seed=2)
    np.testing.assert_array_equal(m1.predict(X).mean, m2.predict(X).mean)
    with pytest.raises(ValueError, match="rows"):
        train_steps(base.copy(), X, Y[:10], C, steps=1)


def test_train_config_from_dict():
    assert TrainConfig.from_dict({"lr": 0.01}).lr == 0.01
    with pytest.raises(ValueError, match="learning_rate"):
        TrainConfig.from_dict({"learning_rate": 0.01})
    with pytest.raises(ValueError, match="patience"):
        TrainConfig(patience=0)


def test_a_fit_that_validates_no_epoch_raises():
    """A diverged fit (every validation NLL non-finite) raises instead of returning the untrained
    weights as if selected; NaN settings are refused by the config itself."""
    from traversability.learning.training import FitError

    rng = np.random.default_rng(1)
    basis = np.linalg.qr(rng.standard_normal((384, 384)))[0]
    tr, va = heteroscedastic(200, rng, basis), heteroscedastic(50, rng, basis)
    model = TraversabilityModel.from_training_data(*tr, seed=0)
    with pytest.raises(FitError, match="validation selected no epoch"):
        fit(model, tr, va, TrainConfig(lr=1e12, max_epochs=3, patience=2), seed=0, progress=False)
    for key in ("weight_decay", "min_delta", "lambda_e"):
        with pytest.raises(ValueError, match=key):
            TrainConfig(**{key: float("nan")})
