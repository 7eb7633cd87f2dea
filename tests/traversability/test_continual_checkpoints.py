"""Continual learner (Sec. III-D): gate wiring and the deployed model's checkpoint (atomic writes,
SIGKILL mid-write, resume)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import torch

from tests.traversability.continual_helpers import ROOT, _data, _feed, _model
from traversability.continual import gate
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.learning.regressor import TraversabilityModel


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
    from continual_helpers import _data, _model, _feed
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
    from continual_helpers import _data, _model, _feed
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
