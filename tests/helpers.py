"""Small shared test fixtures' builders."""

from __future__ import annotations

import numpy as np


def tiny_model(dim: int = 384, seed: int = 0):
    """An untrained-but-valid TraversabilityModel (scalers and score reference fitted on noise)."""
    from traversability.learning.regressor import RegressorConfig, TraversabilityModel

    rng = np.random.default_rng(seed)
    X = rng.normal(size=(200, dim)).astype(np.float32)
    Y = rng.normal(size=(200, 5)) * [0.01, 50, 0.3, 1.0, 300] + [0.02, 100, 0.5, 2.0, 500]
    m = TraversabilityModel.from_training_data(X, Y, np.ones_like(Y), RegressorConfig(input_dim=dim), seed=seed)
    m.set_score_reference(X)
    return m
