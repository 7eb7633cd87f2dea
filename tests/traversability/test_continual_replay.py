"""Continual learner (Sec. III-D): validation partition, near-duplicates and the replay bounds."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from tests.traversability.continual_helpers import DIM, ROOT, _data, _feed, _model, _no_train
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.continual.replay import (
    DescriptorIndex,
    SlipMemory,
    is_validation,
    partition_key,
)


# ---- partition and duplicates -------------------------------------------------------------
def test_partition_is_stable_across_processes():
    keys = [("sess_a", 0.1 * i) for i in range(300)] + [("sess_b", 1234.5678901 + i) for i in range(300)]
    here = [is_validation(s, t) for s, t in keys]
    code = (
        "import json,sys; from traversability.continual.replay import is_validation; "
        "keys=json.loads(sys.stdin.read()); print(json.dumps([is_validation(s,t) for s,t in keys]))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        input=json.dumps(keys),
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONHASHSEED": "987"},
        cwd=ROOT,
        check=True,
    )
    assert json.loads(out.stdout) == here
    assert 0.14 < np.mean(here) < 0.26
    assert partition_key("s", 1.0000000001) == partition_key("s", 1.0)  # microsecond rounding


def test_same_stamp_contacts_share_a_partition():
    learner = ContinualLearner(_model(), _data(20, 9), ContinualConfig(min_recent_train=10**6))
    X, Y, C = _data(4 * 400, seed=1)
    status = np.array(_feed(learner, X, Y, C, feet_per_stamp=4)).reshape(400, 4)
    assert np.all(status == status[:, :1])
    assert set(status[:, 0]) == {"train", "validation"}
    assert 0.14 < np.mean(status[:, 0] == "validation") < 0.26


def test_near_duplicates_rejected_by_cosine():
    rng = np.random.default_rng(0)
    a = rng.normal(size=DIM)
    b = rng.normal(size=DIM)
    b -= b @ a / (a @ a) * a  # orthogonal to a
    a_u, b_u = a / np.linalg.norm(a), b / np.linalg.norm(b)

    def at_cos(c):
        return c * a_u + np.sqrt(1 - c * c) * b_u

    idx = DescriptorIndex(DIM)
    idx.add(a)
    assert idx.max_cosine(3.0 * a) == pytest.approx(1.0)
    assert idx.max_cosine(at_cos(0.996)) == pytest.approx(0.996)
    learner = ContinualLearner(_model(), _data(20, 9), ContinualConfig(min_recent_train=10**6))
    y, c = np.full(5, 0.1), np.ones(5)
    assert learner.observe(a, y, c, "s", 0.0) != "duplicate"
    assert learner.observe(2.0 * a, y, c, "s", 1.0) == "duplicate"
    assert learner.observe(at_cos(0.996), y, c, "s", 2.0) == "duplicate"
    assert learner.observe(at_cos(0.994), y, c, "s", 3.0) != "duplicate"
    assert learner.stats()["duplicates"] == 2


# ---- bounds --------------------------------------------------------------------------------
def test_bounds_over_a_10k_stream():
    cfg = ContinualConfig(seed=3)
    sizes = []

    def recorder(cand, X, Y, C, steps, seed):
        sizes.append((len(X), steps))

    learner = ContinualLearner(_model(), _data(100, 9), cfg, trainer=recorder)
    rng = np.random.default_rng(4)
    X, Y, C = _data(10_000, seed=5)
    Y[:, 0] = rng.lognormal(-4.5, 1.0, len(Y))  # heavy-tailed slip
    _feed(learner, X, Y, C)
    ev = learner.events
    assert len(ev) >= 140  # ~10k * 0.8 / 50 opportunities
    assert max(e["n_replay"] for e in ev) == 150  # the bound is reached and never exceeded
    assert all(e["n_replay"] <= 150 and e["n_memory"] <= 1000 for e in ev)
    assert all(e["n_recent_train"] >= 50 and e["n_recent_val"] >= 10 for e in ev)
    assert all(n - e["n_recent_train"] == e["n_replay"] and s == 50 for (n, s), e in zip(sizes, ev))
    assert len(learner.memory) == 1000
    counts = np.bincount(learner.memory.bins(), minlength=10)
    assert counts.max() - counts.min() <= 1  # stratified: every slip decile keeps its share


def test_memory_keeps_each_slip_band_share():
    mem = SlipMemory(dim=2, capacity=100, n_bins=10, seed=0)
    rng = np.random.default_rng(0)
    for k in range(40):  # 2000 nominal, then 100 slippery contacts
        slip = rng.uniform(0, 0.01, 50) if k < 38 else rng.uniform(0.1, 0.2, 50)
        Y = np.zeros((50, 5))
        Y[:, 0] = slip
        mem.add(rng.normal(size=(50, 2)), Y, np.ones((50, 5)))
    assert len(mem) == 100
    # the slippery 100 are ~4.8 % of what was seen: their top-decile band holds 10 slots, all kept for them
    assert np.sum(mem.Y[:, 0] >= 0.1) >= 4
    idx = mem.draw(30, np.random.default_rng(1))
    assert len(idx) == 30 and len(set(idx.tolist())) == 30
    assert np.bincount(mem.bins()[idx], minlength=10).max() <= 3


def test_offline_samples_join_the_bounded_replay():
    sizes = []
    learner = ContinualLearner(
        _model(),
        _data(50, 9),
        ContinualConfig(seed=1),
        offline=_data(500, seed=6),
        trainer=lambda cand, X, Y, C, steps, seed: sizes.append(len(X)),
    )
    _feed(learner, *_data(400, seed=2))
    ev = learner.events
    assert ev[0]["n_memory"] > 0 and ev[0]["n_replay"] == 150  # empty memory: all 150 from offline
    assert all(e["n_replay"] == 150 for e in ev)  # later: 75 offline + 75 memory
    assert [n - e["n_recent_train"] for n, e in zip(sizes, ev)] == [150] * len(ev)
    naive = ContinualLearner(
        _model(), _data(50, 9), ContinualConfig(variant="naive"), offline=_data(500, seed=6), trainer=_no_train
    )
    _feed(naive, *_data(200, seed=2))
    assert naive.events and all(e["n_replay"] == 0 for e in naive.events)


def test_consolidating_candidates_replay_every_memory_and_offline_row():
    sizes = []
    cfg = ContinualConfig(seed=1, replay_scope="consolidate", replay_max=150)
    learner = ContinualLearner(
        _model(),
        _data(50, 9),
        cfg,
        offline=_data(500, seed=6),
        trainer=lambda cand, X, Y, C, steps, seed: sizes.append(len(X)),
    )
    _feed(learner, *_data(400, seed=2))
    ev = learner.events
    assert len(ev) >= 2
    # memory before the update (n_memory counts after it) plus all 500 offline rows, not 150
    mem_before = [0] + [e["n_memory"] for e in ev[:-1]]
    assert [e["n_replay"] for e in ev] == [m + 500 for m in mem_before]
    assert [n - e["n_recent_train"] for n, e in zip(sizes, ev)] == [e["n_replay"] for e in ev]
    with pytest.raises(ValueError, match="replay_scope"):
        ContinualConfig(replay_scope="all")


def test_every_nth_candidate_is_a_refit_on_everything_held(monkeypatch):
    import traversability.continual.learner as learner_mod

    seen = []
    real = learner_mod.refit_candidate

    def spy(deployed, data, selection, seed, lambda_e):
        seen.append((len(data[0]), len(selection[0])))
        return real(deployed, data, selection, seed, lambda_e)

    monkeypatch.setattr(learner_mod, "refit_candidate", spy)
    offline, selection = _data(300, seed=6), _data(60, seed=7)
    cfg = ContinualConfig(seed=1, refit_every=2)
    learner = ContinualLearner(_model(), _data(50, 9), cfg, offline=offline, selection=selection, trainer=_no_train)
    deployed_score = learner.deployed.score
    _feed(learner, *_data(300, seed=2))
    ev = learner.events
    assert len(ev) >= 4
    assert [e["candidate"] for e in ev] == ["steps", "refit"] * (len(ev) // 2) + ["steps"] * (len(ev) % 2)
    refits = [e for e in ev if e["candidate"] == "refit"]
    # recent block + whole memory before the update + all 300 offline rows; stopped on the selection split
    assert [n for n, _ in seen] == [e["n_recent_train"] + e["n_replay"] for e in refits]
    mem_before = [0] + [e["n_memory"] for e in ev[:-1]]
    assert all(e["n_replay"] == m + 300 for e, m in zip(ev, mem_before) if e["candidate"] == "refit")
    assert all(n_sel == 60 for _, n_sel in seen)
    assert learner.counts["promoted"] >= 1  # some refit replaced the deployed model ...
    assert learner.deployed.score == deployed_score  # ... and tau kept its reference percentiles
    with pytest.raises(ValueError, match="refit_every needs"):
        ContinualLearner(_model(), _data(50, 9), cfg, offline=offline)
    with pytest.raises(ValueError, match="refit_every"):
        ContinualConfig(refit_every=-1)
    naive = ContinualLearner(
        _model(),
        _data(50, 9),
        ContinualConfig(variant="naive", refit_every=1),
        offline=offline,
        selection=selection,
        trainer=_no_train,
    )
    _feed(naive, *_data(200, seed=2))
    assert naive.events and all(e["candidate"] == "steps" for e in naive.events)  # naive replays nothing


def test_a_refit_that_validates_no_epoch_is_a_non_finite_candidate(monkeypatch):
    """A diverged refit (fit() raises FitError) is rejected as non-finite, never judged on the
    weights it could not validate."""
    import traversability.continual.refit as refit_mod
    from traversability.learning.training import FitError

    def diverged(*_a, **_k):
        raise FitError("validation selected no epoch")

    monkeypatch.setattr(refit_mod, "fit", diverged)  # the refit's own fit diverges
    offline, selection = _data(300, seed=6), _data(60, seed=7)
    cfg = ContinualConfig(seed=1, refit_every=1)
    learner = ContinualLearner(_model(), _data(50, 9), cfg, offline=offline, selection=selection, trainer=_no_train)
    _feed(learner, *_data(200, seed=2))
    assert learner.events and all(e["reason"] == "non_finite_candidate" for e in learner.events)
    assert learner.counts["promoted"] == 0
