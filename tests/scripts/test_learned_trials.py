"""The closed loop with a learned model through the CLI: offline and CL-P on a tiny trained model."""

from __future__ import annotations

import json

import pytest

from scripts.cli import main
from tests.scripts.test_train_cli import _write_shards


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny_train")
    _write_shards(root / "data", n=240)
    assert (
        main(
            [
                "train",
                "--data",
                str(root / "data"),
                "--out",
                str(root / "run"),
                "--seed",
                "0",
                "--max-epochs",
                "3",
                "--no-progress",
            ]
        )
        == 0
    )
    return root / "run" / "model.pt"


def test_offline_and_clp_trials_run_the_learned_loop(tiny_run, tmp_path):
    out = tmp_path / "trials"
    # min_recent_* lowered so the learner tries an update within a few seconds of walking
    cfg = tmp_path / "exp.yaml"
    cfg.write_text("continual:\n  min_recent_train: 4\n  min_recent_val: 1\n  max_steps: 2\n")
    assert (
        main(
            [
                "trials",
                "--config",
                str(cfg),
                "--scenario",
                "quick",
                "--methods",
                "offline,clp",
                "--trials",
                "1",
                "--max-time",
                "6",
                "--model",
                str(tiny_run),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = {r["method"]: r for r in map(json.loads, (out / "trials.jsonl").read_text().splitlines())}
    assert set(rows) == {"offline", "clp"}
    for r in rows.values():
        assert r["reason"] in ("success", "timeout", "fall") and "error" not in r, r.get("error")
        assert r["touchdowns"] > 0 and r["replans"] >= 1 and len(r["trajectory"]) >= 2
    c = rows["clp"]["continual"]
    assert c["observed"] > 0 and c["updates"] >= 1  # the learner saw the robot's contacts and tried
    assert "continual" not in rows["offline"]
    for f in ("tau_offline.png", "tau_clp.png", "config.yaml"):  # the learned methods built a tau map
        assert (out / f).stat().st_size > 0, f
