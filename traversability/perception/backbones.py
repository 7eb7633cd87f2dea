"""Backbones by name: the weight-free texture backbone or DINOv3 (the paper's), one factory.

Kept apart from :mod:`traversability.perception.features` and :mod:`traversability.perception.dino` so neither of
those imports the other (DINOv3 builds on the feature-grid types of ``features``).
"""

from __future__ import annotations

from typing import Any

from traversability.perception.dino import DINOv3Backbone, DINOv3Config
from traversability.perception.features import Backbone, TextureBackbone, TextureBackboneConfig


def make_backbone(name: str = "texture", **config: Any) -> Backbone:
    """Build a backbone by name: ``'texture'`` or ``'dinov3'``; ``config`` sets its config fields."""
    key = name.lower().replace("-", "").replace("_", "")
    if key == "texture":
        return TextureBackbone(TextureBackboneConfig(**config))
    if key in ("dinov3", "dino"):
        return DINOv3Backbone(DINOv3Config(**config))
    raise ValueError(f"backbone {name!r} is unknown; choose 'texture' or 'dinov3'")
