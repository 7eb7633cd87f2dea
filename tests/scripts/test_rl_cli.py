"""`go2trav rl`: argument errors, and PPO runs that write the policy, curve and summary."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scripts.cli import main


def test_bad_arguments_exit_with_status_2(tmp_path, capsys):
    assert main(["rl", "--steps", "0", "--out", str(tmp_path / "a")]) == 2
    assert "--steps" in capsys.readouterr().err
    assert main(["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--out", str(tmp_path / "b")]) == 2
    assert "--model" in capsys.readouterr().err
    assert (
        main(
            [
                "rl",
                "--steps",
                "10",
                "--env",
                "Go2TerrainMap-v0",
                "--model",
                str(tmp_path / "none.pt"),
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 2
    )
    pytest.importorskip("stable_baselines3")
    assert main(["rl", "--steps", "10", "--scenario", "no_such_world", "--out", str(tmp_path / "d")]) == 2
    assert "no_such_world" in capsys.readouterr().err


def _check_run(out, steps):
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps"] >= steps
    assert (out / "policy.zip").stat().st_size > 0
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    episodes = json.loads((out / "episodes.json").read_text())
    assert summary["episodes"] == len(episodes)
    return summary, episodes


def test_ppo_2048_steps_on_go2terrain(tmp_path):
    """The issue's 2048-step PPO run (~45 s on one core): 20 s episodes so the curve has points."""
    sb3 = pytest.importorskip("stable_baselines3")
    out = tmp_path / "run"
    assert (
        main(
            [
                "rl",
                "--steps",
                "2048",
                "--env",
                "Go2Terrain-v0",
                "--scenario",
                "quick",
                "--out",
                str(out),
                "--max-episode-s",
                "20",
                "--epochs",
                "2",
            ]
        )
        == 0
    )
    summary, episodes = _check_run(out, 2048)
    assert summary["n_steps"] == 2048 and len(episodes) >= 1
    policy = sb3.PPO.load(out / "policy.zip", device="cpu")
    assert set(policy.observation_space.spaces) == {"proprio", "goal"}


def test_ppo_short_run_on_map_env(tmp_path):
    pytest.importorskip("stable_baselines3")
    import torch

    from traversability.learning.regressor import RegressorConfig, TraversabilityModel

    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 384)).astype(np.float32)
    Y = rng.normal(size=(200, 5))
    m = TraversabilityModel.from_training_data(X, Y, np.ones_like(Y), RegressorConfig(input_dim=384), seed=0)
    m.set_score_reference(X)
    model = m.save(tmp_path / "model.pt")
    out = tmp_path / "map_run"
    assert (
        main(
            [
                "rl",
                "--steps",
                "64",
                "--env",
                "Go2TerrainMap-v0",
                "--model",
                str(model),
                "--scenario",
                "quick",
                "--out",
                str(out),
                "--n-steps",
                "32",
                "--batch-size",
                "16",
                "--epochs",
                "1",
                "--max-episode-s",
                "2",
            ]
        )
        == 0
    )
    summary, episodes = _check_run(out, 64)
    assert summary["env"] == "Go2TerrainMap-v0" and len(episodes) >= 2
