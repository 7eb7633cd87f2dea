"""Continual learner (Sec. III-D): reproducible event logs, thread mode and config checks."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from tests.traversability.continual_helpers import DIM, _data, _feed, _model
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.learning.training import train_steps


# ---- reproducibility and threads --------------------------------------------------------------
def _logged_run(path, seed, mode="inline"):
    learner = ContinualLearner(
        _model(),
        _data(60, 9),
        ContinualConfig(variant="clp", seed=seed, mode=mode),
        checkpoint_path=path.with_suffix(".pt"),
        event_log=path,
    )
    X, Y, C = _data(400, seed=2, shift=0.5)
    _feed(learner, X, Y, C)
    learner.wait()
    return learner


def test_inline_event_logs_identical_for_identical_seeds(tmp_path):
    a = _logged_run(tmp_path / "a.jsonl", seed=7)
    _logged_run(tmp_path / "b.jsonl", seed=7)
    _logged_run(tmp_path / "c.jsonl", seed=8)
    text = (tmp_path / "a.jsonl").read_text()
    assert len(text.splitlines()) == len(a.events) >= 5
    assert text == (tmp_path / "b.jsonl").read_text()
    assert text != (tmp_path / "c.jsonl").read_text()
    ev = json.loads(text.splitlines()[0])
    for key in ("J_rec_cur", "J_rec_cand", "J_anc_cur", "J_anc_cand", "decision", "reason"):
        assert key in ev
    # the anchor objective split by indicator adds up to the gate's J_anc, for both models
    for which in ("cur", "cand"):
        shares = ev[f"J_anc_by_indicator_{which}"]
        assert len(shares) == 5 and sum(shares) == pytest.approx(ev[f"J_anc_{which}"], rel=1e-5, abs=1e-6)


def _median_latency(fn, n=25):
    t = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return float(np.median(t))


def test_thread_mode_prediction_does_not_wait_for_training():
    dim = 384
    state = {"started": False}

    def slow(cand, X, Y, C, steps, seed):  # a deliberately slow candidate: real steps, long pauses
        state["started"] = True
        for k in range(12):
            train_steps(cand, X, Y, C, steps=2, seed=seed + k)
            time.sleep(0.1)

    model = _model(dim=dim)
    learner = ContinualLearner(model, _data(50, 9, dim=dim), ContinualConfig(mode="thread"), trainer=slow)
    Xq = _data(2048, seed=11, dim=dim)[0]
    learner.predict(Xq)
    idle = _median_latency(lambda: learner.predict(Xq))
    X, Y, C = _data(120, seed=2, dim=dim)
    t0 = time.perf_counter()
    _feed(learner, X, Y, C)
    feed_s = time.perf_counter() - t0
    deadline = time.monotonic() + 5
    while not state["started"] and time.monotonic() < deadline:
        time.sleep(0.01)
    assert learner.training and state["started"]
    busy = _median_latency(lambda: learner.predict(Xq))
    assert learner.training, "the candidate finished before the measurement ended"
    assert feed_s < 1.0  # observe never ran the training inline
    assert learner.wait(30)
    assert len(learner.events) == 1
    # idle latency before and after the candidate, the larger of the two (the machine's load drifts)
    idle = max(idle, _median_latency(lambda: learner.predict(Xq)))
    assert busy <= 2.0 * idle, f"prediction took {busy * 1e3:.2f} ms while training, {idle * 1e3:.2f} ms idle"


def test_thread_mode_swaps_a_promoted_candidate(tmp_path):
    learner = ContinualLearner(
        _model(), _data(50, 9), ContinualConfig(mode="thread", variant="naive"), checkpoint_path=tmp_path / "live.pt"
    )
    first = learner.deployed
    _feed(learner, *_data(400, seed=2, shift=1.0))
    assert learner.wait(60)
    assert learner.events and all(e["decision"] == "promoted" for e in learner.events)
    assert learner.deployed is not first


def test_config_refuses_unknown_keys_and_bad_values():
    with pytest.raises(ValueError, match="replay_maxx"):
        ContinualConfig.from_dict({"replay_maxx": 3})
    with pytest.raises(ValueError, match="variant"):
        ContinualConfig(variant="gated")
    assert ContinualConfig.from_dict({"lr": "1e-5"}).lr == 1e-5  # YAML 1.1 reads 1e-5 as text
    with pytest.raises(ValueError, match="max_steps"):
        ContinualConfig(max_steps=2.5)
    with pytest.raises(ValueError, match="mode"):
        ContinualConfig(mode="async")
    nan = float("nan")
    for bad in ({"lambda_e": nan}, {"weight_decay": nan}, {"lr_grid": (1e-3, nan)}, {"informative_shift_std": nan}):
        with pytest.raises(ValueError, match=next(iter(bad))):  # each passed a `< 0` or min() check
            ContinualConfig(**bad)
    with pytest.raises(ValueError, match="anchor"):
        ContinualLearner(_model(), (np.zeros((0, DIM)), np.zeros((0, 5)), np.zeros((0, 5))))
    with pytest.raises(ValueError, match="descriptor"):
        ContinualLearner(_model(), _data(5)).observe(np.zeros(3), np.zeros(5), np.ones(5), "s", 0.0)
