"""Learner state save / restore (traversability.continual.checkpoint): a restored learner goes on
exactly as the saved one, so a campaign chain survives a kill between trials."""

from __future__ import annotations

import numpy as np
import pytest

from tests.traversability.continual_helpers import _data, _feed, _model
from traversability.continual.checkpoint import load_learner_state, save_learner_state
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner

CFG = ContinualConfig(min_recent_train=20, min_recent_val=4, max_steps=5, memory_capacity=60, lr=1e-3, seed=3)


def _learner(variant="clp"):
    anchor, offline = _data(80, seed=9), _data(120, seed=10)
    return (
        ContinualLearner(_model(), anchor, ContinualConfig(**{**CFG.to_dict(), "variant": variant}), offline=offline),
        anchor,
        offline,
    )


@pytest.mark.parametrize("variant", ["clp", "replay"])
def test_a_restored_learner_continues_exactly_as_the_saved_one(tmp_path, variant):
    learner, anchor, offline = _learner(variant)
    X, Y, C = _data(400, seed=1, shift=0.5)
    _feed(learner, X[:230], Y[:230], C[:230], session="a")  # several updates, memory over capacity, buffers half full
    assert learner.counts["updates"] >= 3 and len(learner.memory) == CFG.memory_capacity
    assert len(learner._train) + len(learner._val) > 0  # a partial recent block is carried too
    save_learner_state(learner, tmp_path / "s")
    restored = load_learner_state(tmp_path / "s", anchor, offline=offline)
    assert restored.counts == learner.counts and restored.events == learner.events
    for a, b in ((learner, restored),):
        _feed(a, X[230:], Y[230:], C[230:], session="b", t0=100.0)
        _feed(b, X[230:], Y[230:], C[230:], session="b", t0=100.0)
    assert learner.counts == restored.counts
    assert [e["J_rec_cand"] for e in learner.events] == [e["J_rec_cand"] for e in restored.events]
    assert [e["decision"] for e in learner.events] == [e["decision"] for e in restored.events]
    np.testing.assert_array_equal(learner.memory.X, restored.memory.X)
    probe = _data(50, seed=5)[0]
    np.testing.assert_array_equal(learner.predict(probe).mean, restored.predict(probe).mean)


def test_a_fresh_learner_is_not_equal_after_the_same_samples(tmp_path):
    """The control: without the saved memory and counters the later updates differ."""
    learner, anchor, offline = _learner()
    X, Y, C = _data(400, seed=1, shift=0.5)
    _feed(learner, X[:230], Y[:230], C[:230], session="a")
    fresh = ContinualLearner(learner.deployed, anchor, learner.config, offline=offline)
    _feed(learner, X[230:], Y[230:], C[230:], session="b", t0=100.0)
    _feed(fresh, X[230:], Y[230:], C[230:], session="b", t0=100.0)
    assert [e["J_rec_cand"] for e in learner.events[-2:]] != [e["J_rec_cand"] for e in fresh.events[-2:]]
