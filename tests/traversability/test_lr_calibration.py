"""Candidate optimiser and lr calibration (traversability.continual.lr_calibration)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

import traversability.continual.lr_calibration as cal
from traversability.continual.config import ContinualConfig
from traversability.learning.regressor import RegressorConfig, TraversabilityModel, evidential_loss
from traversability.learning.training import OPTIMIZERS, make_optimizer, train_steps

torch.set_num_threads(1)
DIM = 16


def _data(n, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, DIM)).astype(np.float32)
    Y = np.column_stack(
        [0.01 * np.abs(X[:, 0]) + 0.01, 38 + X[:, 1], 0.3 + 0.05 * X[:, 2], 0.8 + 0 * X[:, 3], 900 + 50 * X[:, 4]]
    )
    Y = Y + rng.normal(size=(n, 5)) * 0.01
    return X, Y, rng.uniform(0.3, 1.0, (n, 5))


@pytest.fixture(scope="module")
def fitted():
    X, Y, C = _data(300)
    m = TraversabilityModel.from_training_data(X, Y, C, config=RegressorConfig(input_dim=DIM), seed=0)
    train_steps(m, X, Y, C, steps=300, lr=1e-3, seed=0)
    sel = _data(80, seed=1)
    return m, (X, Y, C), sel


def test_sgd_step_is_minus_lr_times_the_clipped_gradient():
    X, Y, C = _data(64)
    base = TraversabilityModel.from_training_data(X, Y, C, config=RegressorConfig(input_dim=DIM), seed=3)
    probe = base.copy()
    xs = probe.standardise(X)
    ys = torch.from_numpy(probe.y_scaler.transform(Y).astype(np.float32))
    loss = evidential_loss(probe.net(xs), ys, torch.from_numpy(C.astype(np.float32)), lambda_e=0.01)
    loss.backward()
    torch.nn.utils.clip_grad_norm_(probe.net.parameters(), 10.0)
    stepped = base.copy()
    train_steps(stepped, X, Y, C, steps=1, lr=1e-3, batch_size=64, optimizer="sgd", momentum=0.0)
    for p0, g, p1 in zip(base.net.parameters(), probe.net.parameters(), stepped.net.parameters()):
        np.testing.assert_allclose((p1 - p0).detach().numpy(), -1e-3 * g.grad.numpy(), atol=1e-7)
    with pytest.raises(ValueError, match="optimizer"):
        make_optimizer(base.net.parameters(), "rmsprop", 1e-3)
    assert set(OPTIMIZERS) == {"adamw", "sgd"}


def test_config_optimizer_is_checked_and_reaches_the_candidate_trainer(fitted, monkeypatch):
    with pytest.raises(ValueError, match="optimizer"):
        ContinualConfig(optimizer="adam")
    with pytest.raises(ValueError, match="momentum"):
        ContinualConfig(momentum=1.0)
    seen = []
    import traversability.continual.learner as learner_mod

    real = learner_mod.train_steps
    monkeypatch.setattr(learner_mod, "train_steps", lambda *a, **k: seen.append(k["optimizer"]) or real(*a, **k))
    m, fit, sel = fitted
    for name in OPTIMIZERS:
        cal.null_candidate_changes(m, fit, sel, ContinualConfig(optimizer=name, calibration_k=1), 1e-4)
    assert seen == list(OPTIMIZERS)


def test_calibration_takes_the_top_of_the_stable_range(fitted, monkeypatch):
    """Signed medians; a lone lr passing above the first failing one is not taken."""
    m, fit, sel = fitted
    medians = {1e-1: -0.003, 1e-2: 0.02, 1e-3: 0.0014, 1e-4: -0.002, 1e-5: 0.0001}
    monkeypatch.setattr(cal, "null_candidate_changes", lambda m_, f_, s_, c_, lr: np.full(5, medians[lr]))
    cc = ContinualConfig(lr_grid=tuple(medians))
    c = cal.calibrate_lr(m, fit, sel, cc)
    assert c.chosen_lr == 1e-3 and c.per_lr_median_change[1e-4] == -0.002 and c.per_lr_median_abs_change[1e-4] == 0.002
    assert c.to_dict()["optimizer"] == cc.optimizer
    medians[1e-5] = 0.01  # the smallest lr fails: nothing is stable, the closest lr is named
    with pytest.raises(cal.CalibrationError, match=r"closest lr 0\.1"):
        cal.calibrate_lr(m, fit, sel, cc)


def test_a_diverging_lr_is_never_calibrated(fitted, monkeypatch):
    """A null candidate that diverges gives a NaN change: the stable range ends below that lr,
    and the error names a finite lr as the closest."""
    m, fit, sel = fitted
    medians = {1e2: np.nan, 1e-3: 0.001, 1e-4: 0.0}
    monkeypatch.setattr(cal, "null_candidate_changes", lambda m_, f_, s_, c_, lr: np.full(5, medians[lr]))
    c = cal.calibrate_lr(m, fit, sel, ContinualConfig(lr_grid=tuple(medians)))
    assert c.chosen_lr == 1e-3
    medians.update({1e-3: np.nan, 1e-4: 0.01})
    with pytest.raises(cal.CalibrationError, match=r"closest lr 0\.0001 changes J by 0\.01000"):
        cal.calibrate_lr(m, fit, sel, ContinualConfig(lr_grid=tuple(medians)))
    row = {"floor_matched": True, "informative_median_gain": np.nan, "optimizer": "sgd"}
    assert cal.choose_optimizer([row, {**row, "informative_median_gain": -0.1, "optimizer": "adamw"}]) == "adamw"
    assert cal.choose_optimizer([row]) is None


def test_null_changes_are_signed_and_informative_candidates_learn(fitted):
    m, fit, sel = fitted
    cc = ContinualConfig(calibration_k=3)
    null = cal.null_candidate_changes(m, fit, sel, replace(cc, optimizer="sgd"), 1e-2)
    gain, floor = cal.informative_candidate_changes(m, fit, sel, replace(cc, optimizer="sgd"), 1e-2, shift_std=1.0)
    assert len(null) == len(gain) == len(floor) == 3
    assert np.median(gain) < -0.05 and np.median(gain) < np.median(null)  # the shifted surface is learnt
    gain0, floor0 = cal.informative_candidate_changes(m, fit, sel, cc, 1e-12)
    assert np.all(gain0 == 0.0) and np.all(floor0 == 0.0)
    assert np.all(cal.null_candidate_changes(m, fit, sel, cc, 1e-12) == 0.0)  # no step, no change


def test_optimizer_table_and_rule(fitted, monkeypatch):
    """Optimisers are compared at their floor-matched lr, not at their null-candidate lr."""
    m, fit, sel = fitted
    grid = (1e-1, 1e-2, 1e-3, 1e-4)
    null = {"adamw": (0.003, 0.01, -0.001, 0.0), "sgd": (0.05, -0.002, 0.001, -0.001)}
    gain = {"adamw": (-0.9, -0.5, -0.2, -0.05), "sgd": (-0.9, -0.3, -0.1, -0.02)}
    floor = {"adamw": (0.1, 0.1, 0.001, 0.0005), "sgd": (0.1, 0.01, 0.002, 0.001)}
    pick = lambda table, c, lr: np.full(5, table[c.optimizer][grid.index(lr)])
    monkeypatch.setattr(cal, "null_candidate_changes", lambda m_, f_, s_, c, lr: pick(null, c, lr))
    monkeypatch.setattr(
        cal, "informative_candidate_changes", lambda m_, f_, s_, c, lr, sh: (pick(gain, c, lr), pick(floor, c, lr))
    )
    table = cal.optimizer_table(m, fit, sel, ContinualConfig(lr_grid=grid))
    assert [(r["optimizer"], r["lr"]) for r in table] == [(o, lr) for o in OPTIMIZERS for lr in grid]
    at = lambda key: {r["optimizer"]: r["lr"] for r in table if r[key]}
    assert at("calibrated") == {"adamw": 1e-3, "sgd": 1e-2}  # adamw 0.1 passes alone above a failing 0.01
    assert at("floor_matched") == {"adamw": 1e-3, "sgd": 1e-4}  # sgd's floor change 0.002 at 1e-3 > rho_max
    assert [r["informative_median_gain"] for r in table if r["optimizer"] == "adamw"] == [None, None, -0.2, -0.05]
    assert cal.choose_optimizer(table) == "adamw"  # -0.2 at its floor-matched lr beats sgd's -0.02
    assert cal.choose_optimizer([]) is None
    # a calibration of one optimiser supplies its null medians: only the other one is trained again
    calls = []
    monkeypatch.setattr(
        cal, "null_candidate_changes", lambda m_, f_, s_, c, lr: calls.append(c.optimizer) or pick(null, c, lr)
    )
    known = cal.calibrate_lr(m, fit, sel, ContinualConfig(lr_grid=grid))
    calls.clear()
    assert cal.optimizer_table(m, fit, sel, ContinualConfig(lr_grid=grid), calibration=known) == table
    assert set(calls) == {"sgd"}


def test_consolidating_null_candidates_replay_the_fit_split_as_in_a_trial(fitted, monkeypatch):
    """With replay_scope consolidate a null candidate sees every memory row plus the fit split as
    offline set (as a trial's learner, given the fit split); bounded ones stay <= replay_max."""
    import traversability.continual.learner as learner_mod

    sizes = []
    real = learner_mod.train_steps
    monkeypatch.setattr(learner_mod, "train_steps", lambda m_, X, *a, **k: sizes.append(len(X)) or real(m_, X, *a, **k))
    m, fit, sel = fitted
    n_fit = len(fit[0])
    base = ContinualConfig(calibration_k=1, memory_capacity=200)
    cal.null_candidate_changes(m, fit, sel, base, 1e-4)
    cal.null_candidate_changes(m, fit, sel, replace(base, replay_scope="consolidate"), 1e-4)
    recent = base.min_recent_train
    assert sizes == [recent + base.replay_max, recent + 200 + n_fit]
