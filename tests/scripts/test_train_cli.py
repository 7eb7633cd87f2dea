"""`go2trav train` end to end on synthetic shards written with the dataset module."""

from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from scripts import train as train_cmd
from scripts.cli import UserError
from traversability.contacts.indicators import INDICATORS
from traversability.learning.dataset import ShardWriter
from traversability.learning.regressor import TraversabilityModel


def _args(argv):
    parser = argparse.ArgumentParser()
    train_cmd.add_arguments(parser)
    return parser.parse_args(argv)


def _write_shards(path, n=400, seed=0):
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=384)
    views = np.random.default_rng(seed + 1).uniform(0.3, 4.0, n)  # view distances, m
    with ShardWriter(path, shard_size=64) as w:
        for i in range(n):
            friction = rng.choice([0.45, 1.1])
            d = friction * direction + 0.05 * rng.normal(size=384)
            slip = 0.02 * (1.2 - friction) + 0.002 * rng.normal()
            y = [
                slip,
                100 + rng.normal(),
                0.3 + 0.2 * friction + 0.02 * rng.normal(),
                1.0 + 0.1 * rng.normal(),
                500 + 50 * rng.normal(),
            ]
            c = np.ones(5)
            if i % 9 == 0:
                c[4], y[4] = 0.0, np.nan
            stamp = float(i // 2) * 0.002  # pairs of feet touch down together
            surface = "floor" if friction > 1 else "ice"
            w.append(d, y, c, "synthetic", stamp, i % 4, 0.0, 0.0, surface, view_distance_m=views[i])


def test_train_writes_model_report_and_figures(tmp_path, capsys):
    data, out = tmp_path / "data", tmp_path / "run"
    _write_shards(data)
    rc = train_cmd.run(
        _args(["--data", str(data), "--out", str(out), "--seed", "1", "--max-epochs", "15", "--no-progress"])
    )
    assert rc == 0
    for name in ("model.pt", "report.json", "report.md", "reliability.png", "scatter.png", "distance.png"):
        assert (out / name).stat().st_size > 0, name
    report = json.loads((out / "report.json").read_text())
    assert sum(report["split"].values()) == 400
    assert set(report["indicators"]) == set(INDICATORS)
    for r in report["indicators"].values():
        assert {"mae", "r2", "c80", "nll"} <= set(r)
    assert report["indicators"]["planar_slip_m"]["r2"] > 0.5  # friction is visible in the descriptor
    md = (out / "report.md").read_text()
    assert "0.3958" in md and "not informative in a rigid simulator" in md
    dist = report["distance"]  # the test split by 0.5 m view-distance bins, per surface
    assert dist["available"] and dist["bins_lo_m"] == [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]
    assert set(dist["groups"]) == {"all", "floor", "ice"}
    assert sum(dist["groups"]["all"]["count"]) == report["split"]["test"]
    assert "By view distance" in md
    model = TraversabilityModel.load(out / "model.pt")
    assert model.score is not None
    assert "planar_slip_m" in capsys.readouterr().out


def test_train_refuses_bad_input(tmp_path):
    with pytest.raises(UserError, match="does not exist"):
        train_cmd.run(_args(["--data", str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]))
    _write_shards(tmp_path / "few", n=10)
    with pytest.raises(UserError, match="at least"):
        train_cmd.run(_args(["--data", str(tmp_path / "few"), "--out", str(tmp_path / "o")]))
    (tmp_path / "cfg.yaml").write_text("train:\n  learning_rate: 0.1\n")
    with pytest.raises(UserError, match="learning_rate"):
        train_cmd.run(
            _args(
                ["--data", str(tmp_path / "few"), "--out", str(tmp_path / "o"), "--config", str(tmp_path / "cfg.yaml")]
            )
        )


def test_train_with_distance_input_feeds_the_distance_to_the_model_and_its_learners(tmp_path):
    data, out, cfg = tmp_path / "data", tmp_path / "run", tmp_path / "cfg.yaml"
    _write_shards(data, n=200)
    cfg.write_text("regressor: {input_dim: 385, distance_input: true}\n")
    argv = ["--data", str(data), "--out", str(out), "--config", str(cfg), "--max-epochs", "3", "--no-progress"]
    assert train_cmd.run(_args(argv)) == 0
    model = TraversabilityModel.load(out / "model.pt")
    assert model.config.distance_input and model.config.input_dim == 385
    report = json.loads((out / "report.json").read_text())
    assert report["config"]["regressor"]["distance_input"] is True
    # the continual learner's anchor / replay sets come from here: they carry the distance column
    samples, tr, va, te = train_cmd.load_training_split(out)
    assert samples.X.shape == (200, 385)
    np.testing.assert_allclose(samples.X[:, -1], samples.view_distance_m, rtol=1e-6)
    assert np.isfinite(model.nll(*samples[te].arrays))
    # the split is that of the descriptors alone (the same as without the option)
    plain = tmp_path / "plain"
    assert train_cmd.run(_args(["--data", str(data), "--out", str(plain), "--max-epochs", "1", "--no-progress"])) == 0
    np.testing.assert_array_equal(np.load(plain / "split.npz")["test"], te)


def test_train_with_distance_input_refuses_shards_without_distances_and_a_wrong_width(tmp_path):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text("regressor: {input_dim: 385, distance_input: true}\n")
    old = tmp_path / "old"
    with ShardWriter(old, shard_size=64) as w:  # no view distance recorded (NaN), as in older shards
        rng = np.random.default_rng(0)
        for i in range(60):
            w.append(rng.normal(size=384), [0.01, 100, 0.5, 1.0, 500], np.ones(5), "s", i * 0.01, i % 4, 0, 0, "floor")
    with pytest.raises(UserError, match=r"^--data: the model takes the view distance.*60 of \d+ rows have none"):
        train_cmd.run(_args(["--data", str(old), "--out", str(tmp_path / "o"), "--config", str(cfg)]))
    cfg.write_text("regressor: {distance_input: true}\n")  # input_dim 384 leaves 383 for the descriptor
    with pytest.raises(UserError, match="regressor.input_dim is 384 and regressor.distance_input adds"):
        train_cmd.run(_args(["--data", str(old), "--out", str(tmp_path / "o"), "--config", str(cfg)]))
