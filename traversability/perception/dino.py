"""The paper's backbone: a frozen DINOv3 ViT-S/16 through Hugging Face ``transformers``.

Paper, Sec. III-A: the RGB image is resized to 576 x 576 and the frozen DINOv3 ViT-S/16
returns a 36 x 36 grid of 384-d patch tokens. Here the image is resized (area
interpolation), normalised with the ImageNet mean and standard deviation, passed through
``DINOv3ViTModel`` in eval mode without gradients, and the class and register tokens are
dropped from the final (layer-normed) hidden states.

Weights are never downloaded. Install the extra (``pip install go2-traversability[dino]``)
and point :attr:`DINOv3Config.model_dir` or the ``GO2TRAV_DINOV3_DIR`` environment variable
at a folder written by ``save_pretrained`` of ``facebook/dinov3-vits16-pretrain-lvd1689m``::

    from transformers import AutoModel
    AutoModel.from_pretrained("facebook/dinov3-vits16-pretrain-lvd1689m").save_pretrained("dinov3")
    # then: GO2TRAV_DINOV3_DIR=dinov3 ...
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from traversability.perception.features import FeatureGrid, check_rgb
from traversability.perception.footprints import PatchGrid

#: environment variable naming the weights folder when the config gives none
ENV_DIR = "GO2TRAV_DINOV3_DIR"
IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)

_HOW_TO = (
    f"install the extra with `pip install go2-traversability[dino]` and set "
    f"DINOv3Config.model_dir or {ENV_DIR} to a folder written by `save_pretrained` of "
    "facebook/dinov3-vits16-pretrain-lvd1689m (e.g. AutoModel.from_pretrained(...)"
    ".save_pretrained(folder) on a machine with access to the weights)"
)


class BackboneUnavailable(RuntimeError):
    """The DINOv3 backbone cannot be built here (no ``transformers`` or no weights folder)."""


@dataclass(frozen=True)
class DINOv3Config:
    """Settings of :class:`DINOv3Backbone`; ``model_dir`` None means ``$GO2TRAV_DINOV3_DIR``."""

    model_dir: str | None = None
    input_size: tuple[int, int] = (576, 576)  # (height, width), multiples of the patch size
    device: str = "cpu"
    #: torch intra-op threads while the backbone runs (None: leave torch's setting alone)
    num_threads: int | None = None

    def __post_init__(self) -> None:
        h, w = self.input_size
        if h <= 0 or w <= 0:
            raise ValueError(f"DINOv3Config.input_size must be positive, got {self.input_size}")
        if self.num_threads is not None and self.num_threads < 1:
            raise ValueError(f"DINOv3Config.num_threads must be >= 1, got {self.num_threads}")

    def resolve_dir(self) -> Path:
        """The weights folder, checked to exist; a clear error says how to provide one."""
        raw = self.model_dir if self.model_dir is not None else os.environ.get(ENV_DIR)
        if not raw:
            raise BackboneUnavailable(f"no DINOv3 weights folder given: {_HOW_TO}")
        path = Path(raw).expanduser()
        if not (path / "config.json").is_file():
            raise BackboneUnavailable(
                f"DINOv3 weights folder {str(path)!r} does not exist or has no config.json: {_HOW_TO}"
            )
        return path


def _import_transformers():
    try:
        import torch
        from transformers import DINOv3ViTModel
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise BackboneUnavailable(f"the DINOv3 backbone needs `transformers` ({exc}): {_HOW_TO}") from exc
    return torch, DINOv3ViTModel


class DINOv3Backbone:
    """Frozen DINOv3 ViT patch tokens, (H/16, W/16, hidden) for an input of H x W (36 x 36 x 384)."""

    def __init__(self, config: DINOv3Config = DINOv3Config(), model: Any | None = None) -> None:
        """Load the model from the config's folder, or wrap an already built ``DINOv3ViTModel``."""
        torch, model_cls = _import_transformers()
        self._torch = torch
        self.config = config
        if model is None:
            path = config.resolve_dir()
            try:
                model = model_cls.from_pretrained(str(path))
            except (OSError, ValueError) as exc:
                raise BackboneUnavailable(
                    f"could not load DINOv3 weights from {str(path)!r} ({exc}): {_HOW_TO}"
                ) from exc
        self.model = model.to(config.device).eval()
        for p in self.model.parameters():
            p.requires_grad_(False)
        mcfg = self.model.config
        ps = mcfg.patch_size
        self.patch_size: tuple[int, int] = (ps, ps) if isinstance(ps, int) else (int(ps[0]), int(ps[1]))
        h, w = config.input_size
        if h % self.patch_size[0] or w % self.patch_size[1]:
            raise ValueError(
                f"DINOv3Config.input_size {config.input_size} must be multiples of the "
                f"model's patch size {self.patch_size}"
            )
        self.num_prefix_tokens = 1 + int(getattr(mcfg, "num_register_tokens", 0) or 0)
        self.descriptor_dim: int = int(mcfg.hidden_size)
        self.grid: tuple[int, int] = (h // self.patch_size[0], w // self.patch_size[1])
        self.input_size: tuple[int, int] | None = (h, w)
        self._mean = torch.tensor(IMAGENET_MEAN, dtype=torch.float32).view(1, 3, 1, 1)
        self._std = torch.tensor(IMAGENET_STD, dtype=torch.float32).view(1, 3, 1, 1)

    def preprocess(self, rgb: np.ndarray):
        """uint8 RGB (H, W, 3) -> normalised float tensor (1, 3, h, w) at the input size."""
        img = check_rgb(rgb)
        h, w = self.config.input_size
        if img.shape[:2] != (h, w):
            shrink = img.shape[0] > h or img.shape[1] > w
            img = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
        x = self._torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1)[None].float() / 255.0
        return ((x - self._mean) / self._std).to(self.config.device)

    def __call__(self, rgb: np.ndarray) -> FeatureGrid:
        torch = self._torch
        H, W = np.asarray(rgb).shape[:2]
        x = self.preprocess(rgb)
        old_threads = torch.get_num_threads()
        if self.config.num_threads is not None:
            torch.set_num_threads(self.config.num_threads)
        try:
            with torch.no_grad():
                tokens = self.model(pixel_values=x).last_hidden_state
        finally:
            if self.config.num_threads is not None:
                torch.set_num_threads(old_threads)
        rows, cols = self.grid
        patches = tokens[0, self.num_prefix_tokens :, :]
        if patches.shape[0] != rows * cols:
            raise RuntimeError(f"DINOv3 returned {patches.shape[0]} patch tokens, expected {rows} x {cols}")
        feats = patches.reshape(rows, cols, -1).float().cpu().numpy()
        return FeatureGrid(
            features=np.ascontiguousarray(feats, dtype=np.float32), patch_grid=PatchGrid(int(H), int(W), rows, cols)
        )


def vits16_config(**overrides: Any):
    """A ``DINOv3ViTConfig`` of the ViT-S/16 architecture (12 layers, 384 wide, 6 heads, 4 registers)."""
    _, _ = _import_transformers()
    from transformers import DINOv3ViTConfig

    kw: dict[str, Any] = dict(
        patch_size=16,
        hidden_size=384,
        intermediate_size=1536,
        num_hidden_layers=12,
        num_attention_heads=6,
        num_register_tokens=4,
        image_size=224,
        layerscale_value=1.0,
        use_gated_mlp=False,
    )
    kw.update(overrides)
    return DINOv3ViTConfig(**kw)
