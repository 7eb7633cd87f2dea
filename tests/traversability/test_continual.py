"""Continual learner (Sec. III-D): partition, duplicates, bounds, gate wiring, checkpoints, threads."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from traversability.continual import gate
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.continual.replay import (
    DescriptorIndex,
    SlipMemory,
    is_validation,
    partition_key,
)
from traversability.learning.regressor import RegressorConfig, TraversabilityModel
from traversability.learning.training import train_steps

torch.set_num_threads(1)
ROOT = Path(__file__).resolve().parents[2]
DIM = 16


def _data(n, seed=0, dim=DIM, shift=0.0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, dim)) + shift
    Y = (
        np.column_stack(
            [
                np.abs(X[:, 0]) * 0.01 + 0.01,
                38 + X[:, 1],
                0.3 + 0.05 * X[:, 2],
                0.8 + 0.05 * X[:, 3],
                900 + 50 * X[:, 4],
            ]
        )
        + rng.normal(size=(n, 5)) * 0.01
    )
    C = rng.uniform(0.3, 1.0, (n, 5))
    return X.astype(np.float32), Y, C


def _model(dim=DIM, seed=0):
    X, Y, C = _data(300, seed=seed, dim=dim)
    m = TraversabilityModel.from_training_data(X, Y, C, config=RegressorConfig(input_dim=dim), seed=seed)
    train_steps(m, X, Y, C, steps=100, seed=seed)
    return m


def _feed(learner, X, Y, C, session="s", t0=0.0, feet_per_stamp=2):
    status = []
    for i in range(len(X)):
        status.append(learner.observe(X[i], Y[i], C[i], session, t0 + 0.25 * (i // feet_per_stamp)))
    return status


def _no_train(cand, X, Y, C, steps, seed):
    pass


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


# ---- gate wiring, checkpoints ---------------------------------------------------------------
def test_naive_promotes_and_checkpoint_holds_the_deployed_model(tmp_path):
    ckpt = tmp_path / "live.pt"
    learner = ContinualLearner(_model(), _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=ckpt)
    first = learner.deployed
    _feed(learner, *_data(120, seed=2, shift=1.0))
    assert learner.events and learner.events[0]["decision"] == "promoted"
    assert learner.deployed is not first
    on_disk = TraversabilityModel.load(ckpt)
    for k, v in learner.deployed.net.state_dict().items():
        assert torch.equal(v, on_disk.net.state_dict()[k])
    assert not list(tmp_path.glob("*.candidate*"))


def test_non_finite_candidate_keeps_the_deployed_model(tmp_path):
    def poison(cand, X, Y, C, steps, seed):
        with torch.no_grad():
            for p in cand.net.parameters():
                p.fill_(float("nan"))

    ckpt = tmp_path / "live.pt"
    learner = ContinualLearner(
        _model(), _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=ckpt, trainer=poison
    )
    before = ckpt.read_bytes()
    first = learner.deployed
    _feed(learner, *_data(120, seed=2))
    assert learner.events[0]["reason"] == gate.NON_FINITE
    assert learner.deployed is first and ckpt.read_bytes() == before
    assert np.all(np.isfinite(learner.predict(_data(5)[0]).mean))


def test_failed_checkpoint_write_keeps_the_deployed_model(tmp_path, monkeypatch):
    ckpt = tmp_path / "live.pt"
    learner = ContinualLearner(_model(), _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=ckpt)
    before, first = ckpt.read_bytes(), learner.deployed

    def broken_save(self, path):
        raise OSError("disk full")

    monkeypatch.setattr(TraversabilityModel, "save", broken_save)
    _feed(learner, *_data(120, seed=2))
    assert learner.events[0]["reason"] == gate.CHECKPOINT_FAILED
    assert learner.deployed is first and ckpt.read_bytes() == before


_CHILD = textwrap.dedent("""
    import os, sys, time, numpy as np, torch
    torch.set_num_threads(1)
    sys.path.insert(0, {tests!r})
    from test_continual import _data, _model, _feed
    from traversability.continual.config import ContinualConfig
    from traversability.continual.learner import ContinualLearner
    out = {out!r}
    m = _model()
    learner = ContinualLearner(m, _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=out + "/live.pt")
    learner.deployed.save(out + "/initial_copy.pt")
    real_fsync = os.fsync
    def slow_fsync(fd):
        open(out + "/writing", "w").close()
        time.sleep(120)
    os.fsync = slow_fsync
    _feed(learner, *_data(120, seed=2))
""")


def _kill_child_at(script: str, marker: Path) -> None:
    """Run ``script`` in a child process and kill it with SIGKILL once it creates ``marker``."""
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        while not marker.exists():
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, f"the child never created {marker.name}"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(10)
    assert proc.returncode == -signal.SIGKILL


def test_sigkill_during_checkpoint_write_leaves_previous_checkpoint(tmp_path):
    _kill_child_at(_CHILD.format(tests=str(Path(__file__).parent), out=str(tmp_path)), tmp_path / "writing")
    assert list(tmp_path.glob(".live.pt.candidate.*.tmp"))  # killed mid-write of the candidate
    prev = TraversabilityModel.load(tmp_path / "initial_copy.pt")
    resumed = ContinualLearner.resume(tmp_path / "live.pt", _data(50, 9), ContinualConfig(variant="naive"))
    for k, v in prev.net.state_dict().items():
        assert torch.equal(v, resumed.deployed.net.state_dict()[k])
    X = _data(10, 3)[0]
    np.testing.assert_array_equal(resumed.predict(X).mean, prev.predict(X).mean)


_CHILD_BETWEEN_RENAMES = textwrap.dedent("""
    import os, sys, time, numpy as np, torch
    torch.set_num_threads(1)
    sys.path.insert(0, {tests!r})
    from test_continual import _data, _model, _feed
    from traversability.continual.config import ContinualConfig
    from traversability.continual.learner import ContinualLearner
    out = {out!r}
    learner = ContinualLearner(_model(), _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=out + "/live.pt")
    learner.deployed.save(out + "/initial_copy.pt")
    real_replace = os.replace
    def paused_replace(src, dst):
        if str(src).endswith(".candidate"):      # the second rename: staging -> live
            open(out + "/between", "w").close()
            time.sleep(120)
        real_replace(src, dst)
    os.replace = paused_replace
    _feed(learner, *_data(120, seed=2))
""")


def test_sigkill_between_the_two_renames_then_resume_cleans_up(tmp_path):
    """Killed after the candidate was staged (rename 1) and before it replaced live.pt (rename 2):
    live.pt is still the previous model, and resume deletes the staged candidate."""
    _kill_child_at(
        _CHILD_BETWEEN_RENAMES.format(tests=str(Path(__file__).parent), out=str(tmp_path)), tmp_path / "between"
    )
    assert (tmp_path / "live.pt.candidate").is_file()  # staged, never swapped in
    prev = TraversabilityModel.load(tmp_path / "initial_copy.pt")
    resumed = ContinualLearner.resume(tmp_path / "live.pt", _data(50, 9), ContinualConfig(variant="naive"))
    assert not list(tmp_path.glob("live.pt.candidate*")) and not list(tmp_path.glob(".live.pt*.tmp"))
    X = _data(10, 3)[0]
    np.testing.assert_array_equal(resumed.predict(X).mean, prev.predict(X).mean)


def test_start_removes_stale_candidate_temporaries(tmp_path):
    (tmp_path / "live.pt.candidate").write_bytes(b"half")
    (tmp_path / ".live.pt.candidate.abc123.tmp").write_bytes(b"half")
    (tmp_path / ".live.pt.xyz.tmp").write_bytes(b"half")
    (tmp_path / "other.pt.candidate").write_bytes(b"kept")
    ContinualLearner(_model(), _data(50, 9), ContinualConfig(variant="naive"), checkpoint_path=tmp_path / "live.pt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["live.pt", "other.pt.candidate"]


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
    with pytest.raises(ValueError, match="anchor"):
        ContinualLearner(_model(), (np.zeros((0, DIM)), np.zeros((0, 5)), np.zeros((0, 5))))
    with pytest.raises(ValueError, match="descriptor"):
        ContinualLearner(_model(), _data(5)).observe(np.zeros(3), np.zeros(5), np.ones(5), "s", 0.0)
