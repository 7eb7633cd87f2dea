"""DINOv3Backbone on a tiny random DINOv3 model saved with ``save_pretrained`` (no downloads)."""

from __future__ import annotations

from importlib.util import find_spec

import numpy as np
import pytest
import torch

from traversability.perception.backbones import make_backbone
from traversability.perception.dino import (
    ENV_DIR,
    IMAGENET_MEAN,
    BackboneUnavailable,
    DINOv3Backbone,
    DINOv3Config,
    vits16_config,
)
from traversability.perception.features import Backbone
from traversability.perception.footprints import PatchGrid

# transformers (the `dino` extra) is imported by the tests that run, not at collection: every
# pytest-xdist worker collects this file, and the import alone takes seconds
pytestmark = pytest.mark.skipif(find_spec("transformers") is None, reason="needs the `dino` extra (transformers)")


@pytest.fixture(scope="module")
def tiny_dir(tmp_path_factory):
    """A 1-layer, 384-wide DINOv3 ViT/16 with 4 register tokens and random weights, on disk."""
    from transformers import DINOv3ViTModel

    torch.manual_seed(0)
    cfg = vits16_config(num_hidden_layers=1, intermediate_size=64, num_attention_heads=2)
    model = DINOv3ViTModel(cfg)
    path = tmp_path_factory.mktemp("dinov3_tiny")
    model.save_pretrained(str(path))
    return path


def _rgb(h=240, w=320, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)


def test_loads_and_returns_patch_grid(tiny_dir):
    b = DINOv3Backbone(DINOv3Config(model_dir=str(tiny_dir), input_size=(96, 128)))
    assert isinstance(b, Backbone)
    assert (b.descriptor_dim, b.grid, b.input_size, b.num_prefix_tokens) == (384, (6, 8), (96, 128), 5)
    img = _rgb()
    out = b(img)
    assert out.features.shape == (6, 8, 384) and out.features.dtype == np.float32
    assert out.patch_grid == PatchGrid(240, 320, 6, 8)  # geometry in the original image
    assert np.all(np.isfinite(out.features))
    assert not b.model.training and not any(p.requires_grad for p in b.model.parameters())
    # same tokens as the model's own output with the class and 4 register tokens dropped
    with torch.no_grad():
        ref = b.model(pixel_values=b.preprocess(img)).last_hidden_state[0, 5:].numpy()
    assert np.allclose(out.flat(), ref, atol=1e-6)
    assert np.array_equal(out.features, b(img).features)  # frozen and deterministic


def test_default_input_is_576_and_grid_36(tiny_dir, monkeypatch):
    monkeypatch.setenv(ENV_DIR, str(tiny_dir))
    b = make_backbone("dinov3")
    assert b.input_size == (576, 576) and b.grid == (36, 36) and b.descriptor_dim == 384
    out = b(_rgb(288, 288))
    assert out.features.shape == (36, 36, 384)
    assert out.patch_grid == PatchGrid(288, 288, 36, 36)


def test_imagenet_normalisation(tiny_dir):
    b = DINOv3Backbone(DINOv3Config(model_dir=str(tiny_dir), input_size=(32, 32)))
    grey = np.full((32, 32, 3), 128, np.uint8)
    x = b.preprocess(grey)
    assert tuple(x.shape) == (1, 3, 32, 32)
    expect = (128 / 255 - np.array(IMAGENET_MEAN)) / np.array([0.229, 0.224, 0.225])
    assert np.allclose(x[0, :, 0, 0].numpy(), expect, atol=1e-6)


def test_missing_weights_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.delenv(ENV_DIR, raising=False)
    with pytest.raises(BackboneUnavailable, match=ENV_DIR) as info:
        DINOv3Backbone(DINOv3Config())
    assert "pip install go2-traversability[dino]" in str(info.value)
    assert "save_pretrained" in str(info.value)
    with pytest.raises(BackboneUnavailable, match="does not exist"):
        DINOv3Backbone(DINOv3Config(model_dir=str(tmp_path / "nowhere")))
    monkeypatch.setenv(ENV_DIR, str(tmp_path))  # exists but holds no model
    with pytest.raises(BackboneUnavailable, match="config.json"):
        make_backbone("dinov3")


def test_input_size_must_fit_patches(tiny_dir):
    with pytest.raises(ValueError, match="patch size"):
        DINOv3Backbone(DINOv3Config(model_dir=str(tiny_dir), input_size=(100, 100)))
    with pytest.raises(ValueError, match="num_threads"):
        DINOv3Config(num_threads=0)


def test_thread_setting_is_restored(tiny_dir):
    before = torch.get_num_threads()
    b = DINOv3Backbone(DINOv3Config(model_dir=str(tiny_dir), input_size=(32, 32), num_threads=1))
    b(_rgb(32, 32))
    assert torch.get_num_threads() == before
