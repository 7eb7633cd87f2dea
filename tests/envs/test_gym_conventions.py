"""Gymnasium conventions: pickling, termination with a reason, finite bounds, RecordVideo."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import envs  # noqa: F401  (registers the envs)
from envs.gym.go2_env import WORLD_MARGIN_M, Go2TerrainEnv

STEP_IN_CHILD = """
import pickle, sys
import numpy as np
env = pickle.loads(sys.stdin.buffer.read())
obs, _ = env.reset(seed=0)
assert obs in env.observation_space
_, r, term, trunc, info = env.step(np.array([0.5, 0.0, 0.0], np.float32))
print(repr(r), info["touchdowns"])
env.close()
"""


def test_pickled_env_steps_in_a_new_process():
    env = gym.make("Go2Terrain-v0", scenario="quick", frame_skip=10)
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.array([0.5, 0.0, 0.0], np.float32))
    blob = pickle.dumps(env)
    env.close()
    out = subprocess.run([sys.executable, "-c", STEP_IN_CHILD], input=blob, capture_output=True, check=True)
    r_child, td_child = out.stdout.decode().split()[-2:]
    assert float(r_child) == r and int(td_child) == info["touchdowns"]  # same episode start, same step


def test_episode_that_walks_off_the_world_terminates_with_reason():
    env = Go2TerrainEnv("quick")
    _, info = env.reset(seed=0, options={"start": (0.9, 3.0, math.pi)})  # facing the x = 0 edge
    assert info["reason"] is None
    for k in range(60):
        _, _, term, trunc, info = env.step(np.array([1.0, 0.0, 0.0], np.float32))
        if term:
            break
    env.close()
    assert term and not trunc and k < 40
    assert info["reason"] == "out_of_world" and not info["fallen"] and not info["is_success"]
    assert info["base_pose"][0] < WORLD_MARGIN_M
    assert info["reward_out_of_world"] == -env.fall_penalty and info["reward_fall"] == 0.0


def test_fall_reason():
    import pybullet as p

    env = Go2TerrainEnv("quick")
    env.reset(seed=0)
    s = env.session
    p.resetBasePositionAndOrientation(
        s.robot.body_id, [2.0, 3.0, 0.3], p.getQuaternionFromEuler([np.pi, 0, 0]), physicsClientId=s.client_id
    )
    _, _, term, _, info = env.step(np.zeros(3, np.float32))
    env.close()
    assert term and info["reason"] == "fall"


def test_observation_bounds_are_finite_where_known():
    env = Go2TerrainEnv("quick")
    space = env.observation_space
    env.close()
    prop, goal = space["proprio"], space["goal"]
    assert np.all(prop.low[6:9] == -1) and np.all(prop.high[6:9] == 1)  # gravity direction
    assert np.all(np.isfinite(goal.low)) and np.all(np.isfinite(goal.high))
    assert goal.high[2] == pytest.approx(math.pi) and goal.high[0] == pytest.approx(10.0)  # 8 x 6 m world


def test_record_video_writes_a_playable_mp4(tmp_path):
    pytest.importorskip("moviepy")

    env = gym.make("Go2Terrain-v0", scenario="quick", render_mode="rgb_array", width=64, height=48, frame_skip=5)
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda ep: True, disable_logger=True)
    env.reset(seed=0)
    for _ in range(6):
        env.step(np.array([0.5, 0.0, 0.0], np.float32))
    env.close()
    videos = sorted((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1
    frames = decoded_frames(videos[0])
    assert len(frames) == 7 and frames[0].shape == (48, 64, 3)  # reset + 6 steps
    assert np.ptp(np.asarray(frames[-1], dtype=int)) > 50  # a picture, not a blank


def decoded_frames(path) -> list[np.ndarray]:
    """Every frame of a video as OpenCV's FFmpeg decoder reads it (a playable file decodes)."""
    import cv2

    cap = cv2.VideoCapture(str(path))
    frames = []
    ok, frame = cap.read()
    while ok:
        frames.append(frame)
        ok, frame = cap.read()
    cap.release()
    return frames
