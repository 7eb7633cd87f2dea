"""Sample shards (append-only, atomic) and the grouped 70/15/15 split."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from traversability.learning.dataset import (
    SampleSet,
    ShardWriter,
    group_ids,
    grouped_split,
    load_samples,
)

ROOT = Path(__file__).resolve().parents[2]


def _write(out, n, shard_size=10, dim=8, seed=0, session="s0", stamps=None):
    rng = np.random.default_rng(seed)
    with ShardWriter(out, shard_size=shard_size) as w:
        for i in range(n):
            c = rng.uniform(0.3, 1.0, 5)
            y = rng.normal(size=5)
            if i % 7 == 0:
                c[1], y[1] = 0.0, np.nan
            stamp = float(i) if stamps is None else stamps[i]
            w.append(rng.normal(size=dim), y, c, session, stamp, i % 4, 0.1 * i, -0.1 * i, "ice" if i % 2 else "floor")
    return w


def test_round_trip_and_append_only(tmp_path):
    w = _write(tmp_path, 25)
    assert [p.name for p in w.written] == ["shard_000000.npz", "shard_000001.npz", "shard_000002.npz"]
    s = load_samples(tmp_path)
    assert len(s) == 25 and s.X.dtype == np.float32 and s.X.shape == (25, 8)
    assert s.Y.shape == s.C.shape == (25, 5)
    assert np.isnan(s.Y[0, 1]) and s.C[0, 1] == 0
    assert list(s.foot[:5]) == ["FL", "FR", "RL", "RR", "FL"]
    assert s.surface[1] == "ice" and s.session_id[0] == "s0"
    np.testing.assert_allclose(s.x[:3], [0.0, 0.1, 0.2])
    # a second writer continues the numbering instead of overwriting
    w2 = _write(tmp_path, 5, seed=1, session="s1")
    assert w2.written[0].name == "shard_000003.npz"
    s2 = load_samples([tmp_path])
    assert len(s2) == 30 and list(s2.session_id[-5:]) == ["s1"] * 5
    sub = s2[np.array([0, 29])]
    assert isinstance(sub, SampleSet) and len(sub) == 2 and sub.session_id[1] == "s1"


def test_writer_refuses_bad_samples(tmp_path):
    w = ShardWriter(tmp_path)
    w.append(np.zeros(4), np.zeros(5), np.ones(5), "s", 0.0, "FL", 0, 0, "floor")
    with pytest.raises(ValueError, match="descriptor has 3 values"):
        w.append(np.zeros(3), np.zeros(5), np.ones(5), "s", 0.0, "FL", 0, 0)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        w.append(np.zeros(4), np.zeros(5), np.full(5, 2.0), "s", 0.0, "FL", 0, 0)
    with pytest.raises(ValueError, match="finite where c > 0"):
        w.append(np.zeros(4), np.full(5, np.nan), np.ones(5), "s", 0.0, "FL", 0, 0)
    with pytest.raises(ValueError, match="foot index"):
        w.append(np.zeros(4), np.zeros(5), np.ones(5), "s", 0.0, 7, 0, 0)
    with pytest.raises(FileNotFoundError):
        load_samples(tmp_path / "missing")


def test_partial_temporary_file_is_ignored(tmp_path):
    _write(tmp_path, 10)
    (tmp_path / ".shard_000001.npz.abc.tmp").write_bytes(b"PK\x03\x04 partial")
    assert len(load_samples(tmp_path)) == 10


def test_killed_writer_leaves_every_shard_loadable(tmp_path):
    script = textwrap.dedent(f"""
        import sys, numpy as np
        sys.path.insert(0, {str(ROOT)!r})
        from traversability.learning.dataset import ShardWriter
        rng = np.random.default_rng(0)
        w = ShardWriter({str(tmp_path)!r}, shard_size=16)
        i = 0
        while True:
            w.append(rng.normal(size=384), rng.normal(size=5), np.ones(5), "kill", float(i), "FL", 0.0, 0.0, "x")
            i += 1
            if i % 16 == 0:
                print(i, flush=True)
    """)
    proc = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    try:
        for _ in range(20):  # let it write at least 20 shards, then kill it mid-stream
            assert proc.stdout.readline(), "writer died early"
        time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    s = load_samples(tmp_path)
    assert len(s) >= 20 * 16 and len(s) % 16 == 0
    np.testing.assert_array_equal(s.stamp_s, np.arange(len(s), dtype=float))


def _groups_fixture(n=600, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 6)).astype(np.float32)
    stamps = np.round(rng.integers(0, n // 2, n) * 0.01, 2)  # about two contacts per stamp
    X[1::10] = X[0::10][: len(X[1::10])]  # some identical descriptors across stamps
    sessions = np.where(np.arange(n) < n // 2, "a", "b")
    z = np.zeros(n)
    return SampleSet(
        X=X,
        Y=rng.normal(size=(n, 5)),
        C=np.ones((n, 5)),
        session_id=sessions,
        stamp_s=stamps,
        foot=np.array(["FL"] * n),
        x=z,
        y=z,
        surface=np.array(["f"] * n),
    )


def test_grouped_split_keeps_groups_together_and_fractions():
    s = _groups_fixture()
    tr, va, te = grouped_split(s, seed=3)
    assert len(np.intersect1d(tr, va)) == len(np.intersect1d(tr, te)) == len(np.intersect1d(va, te)) == 0
    assert len(tr) + len(va) + len(te) == len(s)
    np.testing.assert_allclose(np.array([len(tr), len(va), len(te)]) / len(s), [0.7, 0.15, 0.15], atol=0.03)
    part = np.empty(len(s), int)
    part[tr], part[va], part[te] = 0, 1, 2
    key = np.char.add(s.session_id, s.stamp_s.astype(str))
    for k in np.unique(key):
        assert len(np.unique(part[key == k])) == 1
    for i in range(0, len(s), 10):
        assert part[i] == part[i + 1]  # identical descriptors share a partition
    again = grouped_split(s, seed=3)
    other = grouped_split(s, seed=4)
    assert all(np.array_equal(a, b) for a, b in zip((tr, va, te), again))
    assert not np.array_equal(tr, other[0])


def test_group_ids_link_transitively():
    s = _groups_fixture(n=6)
    X = s.X.copy()
    X[2] = X[0]  # 0 ~ 2 by descriptor
    stamps = np.array([0.0, 1.0, 1.0, 2.0, 3.0, 4.0])  # 1 ~ 2 by stamp (same session "a")
    s = SampleSet(
        X=X, Y=s.Y, C=s.C, session_id=np.array(["a"] * 6), stamp_s=stamps, foot=s.foot, x=s.x, y=s.y, surface=s.surface
    )
    g = group_ids(s)
    assert g[0] == g[1] == g[2] and len(np.unique(g)) == 4
    with pytest.raises(ValueError, match="fractions"):
        grouped_split(s, fractions=(0.5, 0.5, 0.5))
