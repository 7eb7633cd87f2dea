"""The view-distance input reaches the continual learner and the CLI's model check (issue 21)."""

from __future__ import annotations

import numpy as np
import pytest

from scripts.argcheck import check_model
from scripts.errors import UserError
from scripts.rollout import ContinualCallback
from traversability.learning.regressor import RegressorConfig, TraversabilityModel
from traversability.pipeline import CausalSample, TraversabilityPipeline


def _model(cfg: RegressorConfig) -> TraversabilityModel:
    rng = np.random.default_rng(0)
    X = rng.normal(size=(50, cfg.input_dim)).astype(np.float32)
    Y = rng.normal(size=(50, 5)) + 1.0
    m = TraversabilityModel.from_training_data(X, Y, np.ones_like(Y), cfg, seed=0)
    m.set_score_reference(X)
    return m


class _Learner:
    def __init__(self, model):
        self.deployed, self.seen = model, []

    def observe(self, x, y, c, session_id, stamp_s):
        self.seen.append(np.asarray(x))


def test_the_continual_learner_observes_the_descriptor_with_its_view_distance():
    cfg = RegressorConfig(input_dim=385, distance_input=True)
    learner = _Learner(_model(cfg))
    smp = CausalSample(np.ones(384, np.float32), np.ones(5), np.ones(5), 1.0, 0.5, 0, 0.0, 0.0, None, 2.25)
    ContinualCallback(learner, TraversabilityPipeline(None), "s").on_samples([smp])
    (x,) = learner.seen
    assert x.shape == (385,) and x[-1] == pytest.approx(2.25) and np.all(x[:384] == 1)
    plain = _Learner(_model(RegressorConfig()))  # without the option: the descriptor as it is
    ContinualCallback(plain, TraversabilityPipeline(None), "s").on_samples([smp])
    assert plain.seen[0].shape == (384,)


def test_the_model_check_refuses_a_model_the_texture_backbone_cannot_feed(tmp_path):
    good = _model(RegressorConfig(input_dim=385, distance_input=True)).save(tmp_path / "good.pt")
    check_model("--model", str(good))
    bad = _model(RegressorConfig(input_dim=384, distance_input=True)).save(tmp_path / "bad.pt")
    with pytest.raises(UserError, match=r"^--model .*bad\.pt': takes 383-d descriptors plus the view distance; the"):
        check_model("--model", str(bad))
