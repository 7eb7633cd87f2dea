"""Refit candidates: a candidate trained from new parameters on everything the learner holds.

A step candidate (:meth:`~traversability.continual.learner.ContinualLearner.train_candidate`,
the paper's protocol) starts from the deployed parameters and takes <= 50 optimiser steps on
its recent block and replay draw. The deployed model is an early-stopped fit, so further
steps on data it already fits move it past its validation optimum, and a new surface that
looks like a known one is learnt only together with a shift of the known one's predictions:
the anchor test of Eq. (paper_promotion_gate) then refuses it (README "Refit candidates").

A refit candidate is what the offline fit would have produced with the new contacts among its
data: the same network shape and frozen scalers, new parameters (seeded), the offline fit's
settings (:class:`~traversability.learning.training.TrainConfig`, with the continual
``lambda_e``), trained on the offline fit split, the whole online memory and the recent-train
block, early-stopped on the offline model-selection split. The score normaliser stays the
deployed model's, so tau keeps its reference (Sec. III-C). It is judged by the same gate as
every candidate; the anchor and the recent validation block never reach it.
"""

from __future__ import annotations

from traversability.learning.regressor import EvidentialRegressor, TraversabilityModel
from traversability.learning.training import FitError, TrainConfig, fit


def refit_candidate(
    deployed: TraversabilityModel,
    train_set: tuple,
    selection_set: tuple,
    seed: int,
    lambda_e: float = 0.01,
) -> TraversabilityModel | None:
    """A model with ``deployed``'s config, scalers and score normaliser, fitted anew on
    ``train_set`` (X, Y, C) with early stopping on ``selection_set`` (the offline
    model-selection split); None when no epoch validates (:class:`FitError`: a diverged fit, whose
    weights the gate must not judge)."""
    cand = TraversabilityModel(
        EvidentialRegressor(deployed.config, seed=int(seed)), deployed.x_scaler, deployed.y_scaler, deployed.score
    )
    try:
        fit(cand, train_set, selection_set, TrainConfig(lambda_e=lambda_e), seed=int(seed), progress=False)
    except FitError:
        return None
    cand.score = deployed.score  # fit set a reference on its own training rows: keep tau's
    return cand
