"""The view distance as a regressor input (``RegressorConfig.distance_input``, issue 21 item 2)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from traversability.learning.regressor import RegressorConfig, TraversabilityModel, model_inputs
from traversability.learning.training import TrainConfig, fit
from traversability.perception.features import FeatureGrid
from traversability.perception.footprints import PatchGrid
from traversability.pipeline import TraversabilityPipeline, check_model_fits

DIST_CFG = RegressorConfig(input_dim=9, distance_input=True)  # 8-d descriptors + the distance


def _data(n=300, seed=0):
    """Descriptors that say nothing; slip grows with the view distance (so only the column helps)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 8)).astype(np.float32)
    d = rng.uniform(0.2, 4.0, n)
    Y = np.stack([0.002 + 0.004 * d, *(rng.normal(size=(4, n)) + 10)], axis=1)
    return X, d, Y, np.ones_like(Y)


def test_config_counts_the_distance_column_and_loads_from_a_mapping():
    cfg = RegressorConfig.from_dict({"input_dim": 385, "distance_input": True})
    assert cfg.descriptor_dim == 384 and cfg.to_dict()["distance_input"] is True
    assert RegressorConfig().descriptor_dim == 384 and not RegressorConfig().distance_input
    with pytest.raises(ValueError, match="distance_input must be true or false"):
        RegressorConfig(distance_input="yes")


def test_model_inputs_append_the_distance_and_refuse_what_does_not_fit():
    X, d, *_ = _data(5)
    np.testing.assert_array_equal(model_inputs(RegressorConfig(input_dim=8), X), X)  # off: unchanged
    Z = model_inputs(DIST_CFG, X, d)
    assert Z.shape == (5, 9) and Z.dtype == np.float32
    np.testing.assert_array_equal(Z[:, :8], X)
    np.testing.assert_allclose(Z[:, 8], d, rtol=1e-6)
    for dist in (None, np.where(np.arange(5) == 2, np.nan, d)):
        with pytest.raises(ValueError, match=r"regressor\.distance_input.*rows have none") as exc:
            model_inputs(DIST_CFG, X, dist)
        assert "\n" not in str(exc.value)
    with pytest.raises(ValueError, match=r"takes 8-d descriptors plus the view distance"):
        model_inputs(DIST_CFG, Z, d)  # already extended: one column too many


def test_a_model_trained_with_the_distance_scales_it_uses_it_and_keeps_it(tmp_path):
    torch.manual_seed(0)
    X, d, Y, C = _data()
    Z = model_inputs(DIST_CFG, X, d)
    m = TraversabilityModel.from_training_data(Z, Y, C, DIST_CFG, seed=0)
    # the frozen input scaler standardises the distance like any other column
    assert m.x_scaler.mean[-1] == pytest.approx(d.mean()) and m.x_scaler.std[-1] == pytest.approx(d.std())
    col = m.standardise(Z)[:, -1].numpy()
    assert abs(col.mean()) < 1e-5 and col.std() == pytest.approx(1.0, abs=1e-4)
    fit(m, (Z[:240], Y[:240], C[:240]), (Z[240:], Y[240:], C[240:]), TrainConfig(max_epochs=60), progress=False)
    slip = m.predict(m.inputs(X[240:], d[240:])).mean[:, 0]
    assert np.corrcoef(slip, d[240:])[0, 1] > 0.8  # the prediction follows the distance column
    with pytest.raises(ValueError, match="rows have none"):
        m.inputs(X[240:])  # data without distances is refused, not scored as if at 0 m
    m2 = TraversabilityModel.load(m.save(tmp_path / "m.pt"))
    assert m2.config.distance_input and m2.config.descriptor_dim == 8
    np.testing.assert_array_equal(m2.predict(Z).mean, m.predict(Z).mean)
    # a checkpoint written before the field existed loads with the distance off
    state = m.state_dict()
    state["config"] = {k: v for k, v in state["config"].items() if k != "distance_input"}
    state["config"]["input_dim"] = 9
    assert not TraversabilityModel.from_state_dict(state).config.distance_input


class _Backbone:
    descriptor_dim, grid, input_size = 8, (4, 4), None

    def __call__(self, rgb):
        feats = np.random.default_rng(0).normal(size=(4, 4, 8)).astype(np.float32)
        return FeatureGrid(feats, PatchGrid(rgb.shape[0], rgb.shape[1], 4, 4))


class _Frame:
    """A camera 1.5 m above flat ground looking straight down (z along -z of odom)."""

    stamp_s = 1.0
    rgb = np.zeros((16, 16, 3), np.uint8)
    depth_m = np.full((16, 16), 1.5)
    K = np.array([[8.0, 0, 8.0], [0, 8.0, 8.0], [0, 0, 1]])
    T_odom_cam = np.array([[1.0, 0, 0, 2.0], [0, -1.0, 0, 3.0], [0, 0, -1.0, 1.5], [0, 0, 0, 1]])


def test_the_pipeline_scores_patches_with_their_view_distance():
    X, d, Y, C = _data()
    m = TraversabilityModel.from_training_data(model_inputs(DIST_CFG, X, d), Y, C, DIST_CFG, seed=0)
    m.set_score_reference(model_inputs(DIST_CFG, X, d))
    seen = []
    score = m.predict_scores
    m.predict_scores = lambda Z: seen.append(Z) or score(Z)
    pipe = TraversabilityPipeline(_Backbone(), model=m)
    assert pipe.on_frame(_Frame()) > 0
    (Z,) = seen
    assert Z.shape == (16, 9)
    # patch centres lie +-0.375 and +-1.125 m along each axis from the point below the camera
    centres = np.array([(u - 8.0) / 8.0 * 1.5 for u in (2, 6, 10, 14)])
    expected = np.sort(np.hypot(*np.meshgrid(centres, centres)).ravel())
    np.testing.assert_allclose(np.sort(Z[:, -1]), expected, atol=1e-6)


def test_a_model_whose_descriptor_width_differs_from_the_backbone_is_refused():
    X, d, Y, C = _data(40)
    wide = TraversabilityModel.from_training_data(X, Y, C, RegressorConfig(input_dim=8, distance_input=True), seed=0)
    with pytest.raises(ValueError, match=r"takes 7-d descriptors plus the view distance.*gives 8-d"):
        TraversabilityPipeline(_Backbone(), model=wide)
    pipe = TraversabilityPipeline(_Backbone())
    with pytest.raises(ValueError, match="backbone gives 8-d"):
        pipe.set_model(wide)
    check_model_fits(_Backbone(), None)  # no model: nothing to check
