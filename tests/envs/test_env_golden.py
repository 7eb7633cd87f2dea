"""``Go2Terrain-v0`` steps to the numbers it gave before issue 22's env speed-ups, bit for bit.

The env's speed-ups (no foot-force sensor in the env's session, which the env never read;
leaner per-tick bookkeeping) must not change one observation, reward or info value. This
test steps the env through a fixed action sequence (forward, turns, a stop, an episode
that ends and resets) and compares everything it returns with a recording made by the
code before the change (main at 5d08207):

    cd <checkout of 5d08207> && PYTHONPATH=$PWD python <this file> --record tests/data/env_golden.npz

As in ``test_tick_golden.py``, the recording pins this machine's floating-point results
(PyBullet, OpenBLAS' kernels for this CPU); on another CPU the test says so instead of passing.
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

from tests.helpers import assert_equal_to_recording

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "env_golden.npz"

#: step -> action held from that step on
ACTIONS = {0: (0.5, 0.0, 0.0), 40: (0.6, 0.2, 0.5), 80: (0.0, 0.0, 0.0), 100: (0.8, -0.3, -0.6), 140: (1.0, 0.0, 0.0)}
#: info fields recorded as numbers
INFO_KEYS = (
    "distance_m",
    "yaw_error_rad",
    "is_success",
    "fallen",
    "touchdowns",
    "bad_touchdowns",
    "e_bad_pct",
    "path_length_m",
    "reward_progress",
    "reward_bad_touchdown",
    "reward_fall",
    "reward_out_of_world",
    "reward_success",
)


def _digest(image: np.ndarray) -> np.ndarray:
    """Two uint32 of the SHA-256 of an image's bytes (exact as float64): equal images, equal digests."""
    return np.frombuffer(hashlib.sha256(np.ascontiguousarray(image).tobytes()).digest()[:8], np.uint32).astype(float)


def env_rollout(steps: int = 200, **kwargs) -> dict[str, np.ndarray]:
    """Step ``Go2Terrain-v0`` on ``quick`` (start noise, so resets differ) and record what it returns."""
    import gymnasium as gym

    import envs  # noqa: F401  (registers the envs)

    env = gym.make("Go2Terrain-v0", scenario="quick", start_xy_noise_m=0.3, start_yaw_noise_rad=0.3, **kwargs)
    rec: dict[str, list] = {k: [] for k in ("proprio", "goal", "reward", "done", "info", "surfaces", "pose")}
    images: dict[str, list] = {"rgb": [], "depth": []}

    def record(obs, reward, done, info) -> None:
        rec["proprio"].append(obs["proprio"])
        rec["goal"].append(obs["goal"])
        rec["reward"].append(reward)
        rec["done"].append(done)
        rec["info"].append([float(info[k]) for k in INFO_KEYS])
        rec["surfaces"].append([int.from_bytes(s.encode()[:7], "little") for s in info["foot_surfaces"]])
        rec["pose"].append(info["base_pose"])
        for key in ("rgb", "depth"):
            if key in obs:
                images[key].append(_digest(obs[key]))

    obs, info = env.reset(seed=3)
    record(obs, 0.0, False, info)
    action = np.zeros(3, np.float32)
    for k in range(steps):
        if k in ACTIONS:
            action = np.array(ACTIONS[k], np.float32)
        obs, reward, term, trunc, info = env.step(action)
        record(obs, reward, term or trunc, info)
        if term or trunc:
            obs, info = env.reset()
            record(obs, 0.0, False, info)
    env.close()
    out = {k: np.array(v, dtype=np.float64) for k, v in rec.items()}
    out.update({key: np.array(v) for key, v in images.items() if v})
    return out


def camera_rollout() -> dict[str, np.ndarray]:
    """The same with the body camera's rgb and depth in the observation (40 steps)."""
    return {f"camera_{k}": v for k, v in env_rollout(40, observe_rgb=True, observe_depth=True).items()}


def test_env_steps_equal_the_recording_bit_for_bit():
    recorded = np.load(GOLDEN)
    now = env_rollout()
    assert now["done"].sum() >= 1  # an episode ended and the env was reset
    assert_equal_to_recording({k: recorded[k] for k in recorded.files if not k.startswith("camera_")}, now)


def test_camera_env_equals_the_recording_bit_for_bit():
    recorded = np.load(GOLDEN)
    assert_equal_to_recording({k: recorded[k] for k in recorded.files if k.startswith("camera_")}, camera_rollout())


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] != "--record":
        raise SystemExit(f"usage: python {sys.argv[0]} --record OUT.npz")
    np.savez_compressed(sys.argv[2], **env_rollout(), **camera_rollout())
    print("recorded", sys.argv[2])
