"""Benchmark: Gymnasium env steps per second (one step = 0.1 s of sim), one core.

Three configurations of the same scenario, each stepped with a fixed forward command from
a seeded reset (episodes that end are reset and the clock keeps running):

* ``no_camera``: ``Go2Terrain-v0`` with proprio and goal only (the target is >= 50
  steps/s, 5x real time);
* ``camera``: the same with the body camera's ``rgb`` and ``depth`` in the observation
  (frames at 2 Hz, i.e. one every 5 steps);
* ``camera_map``: ``Go2TerrainMap-v0``: camera, texture backbone, regressor and map crop.
  Without ``--model`` a random-weight model of the right width stands in (same cost).

The envs use the tree's controller (``--controller``; the reference by default).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def _random_model(path: Path) -> Path:
    import numpy as np

    from traversability.learning.regressor import RegressorConfig, TraversabilityModel

    rng = np.random.default_rng(0)
    X = rng.normal(size=(256, 384)).astype(np.float32)
    Y = rng.normal(size=(256, 5))
    m = TraversabilityModel.from_training_data(X, Y, np.ones_like(Y), RegressorConfig(input_dim=384), seed=0)
    m.set_score_reference(X)
    return m.save(path)


def _steps_per_s(env, steps: int, repeats: int) -> tuple[float, float, float]:
    """(median, max) steps per wall second and the median per CPU second of this process."""
    import numpy as np

    action = np.array([0.5, 0.0, 0.0], dtype=np.float32)
    rates, cpu_rates = [], []
    env.reset(seed=0)
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(action)
            if term or trunc:
                env.reset()
        rates.append(steps / (time.perf_counter() - t0))
        cpu_rates.append(steps / (time.process_time() - c0))
    return float(np.median(rates)), float(np.max(rates)), float(np.median(cpu_rates))


def bench(args: argparse.Namespace) -> dict:
    """Env steps/s without camera, with camera, and with camera + map (a dict for ``go2trav bench``)."""
    import gymnasium as gym
    import torch

    import envs  # noqa: F401  (registers the envs)
    from scripts.config import experiment_controller

    torch.set_num_threads(1)
    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    scenario = getattr(args, "scenario", None) or "quick"
    n_plain, n_map = (50, 20) if quick else (200, 50)
    backend = experiment_controller(args).backend
    out: dict = {"scenario": scenario, "controller": backend, "sim_s_per_step": 0.1, "repeats": repeats}
    ctrl = {"controller_backend": backend}
    configs = [
        ("no_camera", "Go2Terrain-v0", ctrl, n_plain),
        ("camera", "Go2Terrain-v0", {"observe_rgb": True, "observe_depth": True, **ctrl}, n_map),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        model = getattr(args, "model", None) or _random_model(Path(tmp) / "model.pt")
        configs.append(("camera_map", "Go2TerrainMap-v0", {"model_path": str(model), **ctrl}, n_map))
        for name, env_id, kwargs, steps in configs:
            env = gym.make(env_id, scenario=scenario, **kwargs)
            med, best, med_cpu = _steps_per_s(env, steps, repeats)
            env.close()
            out[name] = {
                "env": env_id,
                "steps": steps,
                "steps_per_s_median": round(med, 2),
                "steps_per_s_max": round(best, 2),
                # per CPU second of this process: the figure to compare on a shared machine
                "steps_per_s_cpu_median": round(med_cpu, 2),
                "real_time_factor": round(0.1 * med, 2),
            }
    out["meets_50_steps_per_s"] = out["no_camera"]["steps_per_s_median"] >= 50.0
    return out
