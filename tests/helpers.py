"""Small shared test fixtures' builders."""

from __future__ import annotations

import numpy as np


def tiny_model(dim: int = 384, seed: int = 0):
    """An untrained-but-valid TraversabilityModel (scalers and score reference fitted on noise)."""
    from traversability.learning.regressor import RegressorConfig, TraversabilityModel

    rng = np.random.default_rng(seed)
    X = rng.normal(size=(200, dim)).astype(np.float32)
    Y = rng.normal(size=(200, 5)) * [0.01, 50, 0.3, 1.0, 300] + [0.02, 100, 0.5, 2.0, 500]
    m = TraversabilityModel.from_training_data(X, Y, np.ones_like(Y), RegressorConfig(input_dim=dim), seed=seed)
    m.set_score_reference(X)
    return m


#: the per-trial metrics two runs of `go2trav trials` must agree on
TRIAL_METRIC_KEYS = (
    "success",
    "reason",
    "time_s",
    "path_length_m",
    "e_bad_pct",
    "bad_time_pct",
    "touchdowns",
    "replans",
    "final_pos_err_m",
    "final_yaw_err_rad",
    "trajectory",
)


def trials_argv(trials: int, seed: int, max_time_s: float, methods: str = "oracle,naive") -> list[str]:
    """``go2trav trials`` on the quick scenario: the arguments the trials tests share."""
    args = {"--scenario": "quick", "--methods": methods, "--trials": trials, "--seed": seed, "--max-time": max_time_s}
    return ["trials", *(str(v) for kv in args.items() for v in kv)]


def trial_rows(out) -> list[dict]:
    """The rows of a trials run's ``trials.jsonl``."""
    import json

    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


def trial_metrics(out) -> list[dict]:
    """:data:`TRIAL_METRIC_KEYS` of every trial, sorted by (method, trial)."""
    return sorted(
        ({k: r[k] for k in TRIAL_METRIC_KEYS} | {"m": r["method"], "t": r["trial"]} for r in trial_rows(out)),
        key=lambda r: (r["m"], r["t"]),
    )


def unicycle(nav, pose, dt: float = 0.1, steps: int = 600):
    """Drive a navigator's commands with a unicycle model from ``pose`` until it succeeds; the final pose."""
    import math

    pose = np.array(pose, dtype=float)
    for k in range(steps):
        vx, _vy, wz = nav.command(k * dt, pose)
        if nav.succeeded:
            break
        pose[0] += math.cos(pose[2]) * vx * dt
        pose[1] += math.sin(pose[2]) * vx * dt
        pose[2] += wz * dt
    return pose


def assert_equal_to_recording(recorded: dict, now: dict) -> None:
    """Every array of a golden recording equals the one computed now, bit for bit (NaN = NaN)."""
    for key, old in recorded.items():
        new = now[key]
        assert new.shape == old.shape, f"{key}: shape {new.shape}, recorded {old.shape}"
        if not np.array_equal(new, old, equal_nan=True):
            first = np.argwhere(~((new == old) | (np.isnan(new) & np.isnan(old))))[0]
            raise AssertionError(
                f"{key} differs from the recording (first at index {tuple(first)}: "
                f"{new[tuple(first)]!r} vs {old[tuple(first)]!r}); on a CPU other than the recording's, "
                "PyBullet and OpenBLAS may round differently: re-record with the old code there"
            )


def figures_only(summary, drop_keys: tuple[str, ...] = (), run_folder: str | None = None):
    """A run summary without what two runs of one command may differ in: wall times (every key with
    ``wall`` in it), the keys ``drop_keys``, and paths under ``run_folder`` (replaced by ``"PATH"``)."""
    if isinstance(summary, dict):
        return {
            k: figures_only(v, drop_keys, run_folder)
            for k, v in summary.items()
            if "wall" not in k and k not in drop_keys
        }
    if isinstance(summary, list):
        return [figures_only(v, drop_keys, run_folder) for v in summary]
    if run_folder is not None and isinstance(summary, str) and summary.startswith(run_folder):
        return "PATH"
    return summary
