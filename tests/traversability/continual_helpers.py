"""Shared helpers of the continual-learner tests (Sec. III-D): synthetic descriptors and
indicators, a small trained model, a contact feed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from traversability.learning.regressor import RegressorConfig, TraversabilityModel
from traversability.learning.training import train_steps

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
DIM = 16


def _data(n, seed=0, dim=DIM, shift=0.0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, dim)) + shift
    Y = (
        np.column_stack(
            [
                np.abs(X[:, 0]) * 0.01 + 0.01,
                38 + X[:, 1],
                0.3 + 0.05 * X[:, 2],
                0.8 + 0.05 * X[:, 3],
                900 + 50 * X[:, 4],
            ]
        )
        + rng.normal(size=(n, 5)) * 0.01
    )
    C = rng.uniform(0.3, 1.0, (n, 5))
    return X.astype(np.float32), Y, C


def _model(dim=DIM, seed=0):
    X, Y, C = _data(300, seed=seed, dim=dim)
    m = TraversabilityModel.from_training_data(X, Y, C, config=RegressorConfig(input_dim=dim), seed=seed)
    train_steps(m, X, Y, C, steps=100, seed=seed)
    return m


def _feed(learner, X, Y, C, session="s", t0=0.0, feet_per_stamp=2):
    status = []
    for i in range(len(X)):
        status.append(learner.observe(X[i], Y[i], C[i], session, t0 + 0.25 * (i // feet_per_stamp)))
    return status


def _no_train(cand, X, Y, C, steps, seed):
    pass
