"""The optimisers the regressor's updates can use, by name (:data:`OPTIMIZERS`).

Configurations validate an optimiser's name against :data:`OPTIMIZERS` without loading
torch (``go2trav``'s parser builds the whole experiment tree, :mod:`scripts.config`, for
every command, also those that never train); :func:`make_optimizer` imports torch when it
builds one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch

#: optimisers :func:`traversability.learning.training.train_steps` can build: ``adamw``
#: (per-parameter normalised steps) and ``sgd`` (steps proportional to the gradient,
#: heavy-ball momentum)
OPTIMIZERS: tuple[str, ...] = ("adamw", "sgd")


def make_optimizer(
    params, name: str, lr: float, weight_decay: float = 0.0, momentum: float = 0.9
) -> torch.optim.Optimizer:
    """A fresh optimiser ``name`` of :data:`OPTIMIZERS` over ``params``."""
    import torch

    if name == "adamw":
        return torch.optim.AdamW(params, lr=lr, weight_decay=weight_decay)
    if name == "sgd":
        return torch.optim.SGD(params, lr=lr, momentum=momentum, weight_decay=weight_decay)
    raise ValueError(f"optimizer must be one of {list(OPTIMIZERS)}, got {name!r}")
