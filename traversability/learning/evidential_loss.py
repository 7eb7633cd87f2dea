"""Evidential losses of the regressor (paper, Sec. III-C, Eq. (paper_evidential_loss)).

The confidence-weighted objective of Eq. (paper_evidential_loss) is the NIG negative
log-likelihood of deep evidential regression (Amini et al., "Deep Evidential Regression",
NeurIPS 2020, Eq. 8), written here in an algebraically equivalent, stabler form, plus
``lambda_e`` times the evidence regulariser. All act on the NIG parameters
(gamma, nu, alpha, beta) of :class:`~traversability.learning.regressor.EvidentialRegressor`.
"""

from __future__ import annotations

import numpy as np
import torch


def nig_nll(
    y: torch.Tensor, gamma: torch.Tensor, nu: torch.Tensor, alpha: torch.Tensor, beta: torch.Tensor
) -> torch.Tensor:
    """Elementwise NIG negative log-likelihood (Amini et al. 2020, Eq. 8).

    It is the negative log-density of the Student-t with 2 alpha degrees of freedom,
    location gamma and scale^2 = beta (1 + nu) / (nu alpha). With Omega = 2 beta (1 + nu),
    Amini's ``-alpha log Omega + (alpha + 1/2) log(nu (y - gamma)^2 + Omega)`` is rewritten
    as ``1/2 log Omega + (alpha + 1/2) log1p(nu (y - gamma)^2 / Omega)``, which avoids the
    cancellation of two large terms when alpha is large.
    """
    omega = 2.0 * beta * (1.0 + nu)
    return (
        0.5 * torch.log(np.pi / nu)
        + 0.5 * torch.log(omega)
        + (alpha + 0.5) * torch.log1p(nu * (y - gamma) ** 2 / omega)
        + torch.lgamma(alpha)
        - torch.lgamma(alpha + 0.5)
    )


def evidence_regulariser(y: torch.Tensor, gamma: torch.Tensor, nu: torch.Tensor, alpha: torch.Tensor) -> torch.Tensor:
    """Elementwise ``|y - gamma| (2 nu + alpha)``, the second term of Eq. (paper_evidential_loss)."""
    return torch.abs(y - gamma) * (2.0 * nu + alpha)


def evidential_loss(
    params: tuple[torch.Tensor, ...], y: torch.Tensor, c: torch.Tensor, lambda_e: float = 0.01
) -> torch.Tensor:
    """Confidence-weighted batch loss of Eq. (paper_evidential_loss).

    ``params`` = (gamma, nu, alpha, beta), ``y`` and ``c`` all (B, H) in standardised target
    units. Entries with ``c == 0`` contribute nothing to the loss or its gradient, whatever
    their target (NaN allowed there). A batch with no confidence at all gives 0.
    """
    gamma, nu, alpha, beta = params
    if y.shape != gamma.shape or c.shape != gamma.shape:
        raise ValueError(
            f"evidential_loss: y {tuple(y.shape)} and c {tuple(c.shape)} must match "
            f"the predictions {tuple(gamma.shape)}"
        )
    active = c > 0
    y_safe = torch.where(active, y, gamma.detach())  # finite stand-in where unused
    ell = nig_nll(y_safe, gamma, nu, alpha, beta) + lambda_e * evidence_regulariser(y_safe, gamma, nu, alpha)
    weights = torch.where(active, c, torch.zeros_like(c))
    total = weights.sum()
    weighted = torch.where(active, weights * ell, torch.zeros_like(ell)).sum()
    return weighted / total if float(total) > 0 else weighted * 0.0
