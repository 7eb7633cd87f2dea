"""Go2TerrainMap-v0 and TraversabilityObservation: the egocentric map crop."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import envs  # noqa: F401  (registers the envs)
from envs.gym.go2_env import Go2TerrainEnv
from envs.gym.wrappers import MAP_CHANNELS, TraversabilityObservation, make_map_env
from traversability.learning.regressor import TraversabilityModel
from traversability.mapping.gridmap import TraversabilityGridMap
from traversability.perception.backbones import make_backbone
from traversability.pipeline import TraversabilityPipeline

torch.set_num_threads(1)

from tests.helpers import tiny_model  # noqa: E402


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    return tiny_model().save(tmp_path_factory.mktemp("model") / "model.pt")


@pytest.fixture(scope="module")
def map_env(model_path):
    e = make_map_env(model_path, scenario="quick")
    yield e
    e.close()


def test_space_and_observation(map_env):
    space = map_env.observation_space["trav_map"]
    assert space.shape == (len(MAP_CHANNELS), 64, 64) and space.dtype == np.float32
    assert set(map_env.observation_space.spaces) == {"proprio", "goal", "trav_map"}
    obs, _ = map_env.reset(seed=0)
    assert obs in map_env.observation_space
    for _ in range(6):
        obs, *_ = map_env.step(np.array([0.5, 0.0, 0.0], np.float32))
    m = obs["trav_map"]
    known = m[2] > 0
    assert known.any() and not known.all()
    assert np.all((m[0] >= 0) & (m[0] <= 1)) and np.all(m[1] >= 0)
    assert np.all(m[:2][:, ~known] == 0)
    # the camera looks ahead: more is known in front of the robot (axis 1 high) than behind
    assert known[40:].sum() > known[:24].sum()
    assert map_env.pipeline.stats.frames >= 2


def test_reset_clears_the_map(map_env):
    map_env.reset(seed=0)
    for _ in range(6):
        map_env.step(np.zeros(3, np.float32))
    obs, _ = map_env.reset(seed=0)
    first = obs["trav_map"].copy()
    assert int(map_env.pipeline.map.observed.sum()) > 0  # the frame at reset only
    obs2, _ = map_env.reset(seed=0)
    np.testing.assert_array_equal(first, obs2["trav_map"])


def _filled_map(center_xy, patch_xy):
    """A map with one observed square (0.4 m) of tau ~ 1 centred at ``patch_xy``."""
    m = TraversabilityGridMap()
    m.recenter(*center_xy)
    x, y = patch_xy
    quad = np.array([[[x - 0.2, y - 0.2], [x + 0.2, y - 0.2], [x + 0.2, y + 0.2], [x - 0.2, y + 0.2]]])
    m.integrate_frame(quad, np.ones((1, 5)), np.full((1, 5), 0.01), 0.0)
    return m


@pytest.mark.parametrize("yaw", [0.0, np.pi / 2])
def test_crop_is_egocentric(model_path, yaw):
    env = Go2TerrainEnv("quick", capture_frames=True)
    pipeline = TraversabilityPipeline(make_backbone("texture"), TraversabilityModel.load(model_path))
    w = TraversabilityObservation(env, pipeline)
    w.reset(seed=0, options={"start": (4.0, 3.0, yaw)})
    x, y, yaw_now = env.base_pose
    # a square 1.5 m ahead of the robot in the world
    ahead = (x + 1.5 * np.cos(yaw_now), y + 1.5 * np.sin(yaw_now))
    pipeline.map = _filled_map((x, y), ahead)
    crop = w.crop()
    ii, jj = np.nonzero(crop[2] > 0)
    assert ii.size >= 9
    # ahead = +x in the crop (axis 1), centred laterally (axis 2)
    assert abs(ii.mean() - (31.5 + 15)) < 1.0 and abs(jj.mean() - 31.5) < 1.0
    np.testing.assert_allclose(crop[0][crop[2] > 0], 1.0 - 0.15 * 0.1, atol=1e-5)
    np.testing.assert_allclose(crop[1][crop[2] > 0], 0.1, atol=1e-5)
    # a square to the robot's left
    left = (x - 1.0 * np.sin(yaw_now), y + 1.0 * np.cos(yaw_now))
    pipeline.map = _filled_map((x, y), left)
    ii, jj = np.nonzero(w.crop()[2] > 0)
    assert abs(ii.mean() - 31.5) < 1.0 and abs(jj.mean() - (31.5 + 10)) < 1.0
    w.close()


def test_registered_map_env_passes_check_env(model_path):
    env = gym.make("Go2TerrainMap-v0", model_path=str(model_path), scenario="quick", max_episode_steps=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # wrapped-env and unbounded-Box warnings
        check_env(env)
    env.close()


def test_stable_baselines3_check_env(map_env):
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb3_env_checker.check_env(map_env, warn=True)


def test_errors(tmp_path, model_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        make_map_env(tmp_path / "missing.pt")
    narrow = tiny_model(dim=16).save(tmp_path / "narrow.pt")
    with pytest.raises(ValueError, match="384"):
        make_map_env(narrow)
    env = Go2TerrainEnv("quick")  # no camera
    pipeline = TraversabilityPipeline(make_backbone("texture"), TraversabilityModel.load(model_path))
    with pytest.raises(ValueError, match="capture_frames"):
        TraversabilityObservation(env, pipeline)
    env.close()
    cam_env = Go2TerrainEnv("quick", capture_frames=True)
    with pytest.raises(ValueError, match="no model"):
        TraversabilityObservation(cam_env, TraversabilityPipeline(make_backbone("texture"), None))
    cam_env.close()


def test_map_env_pickles_and_bounds_the_known_channels(model_path):
    import pickle

    env = gym.make("Go2TerrainMap-v0", model_path=str(model_path), scenario="quick", frame_skip=10)
    space = env.observation_space["trav_map"]
    assert np.all(space.high[0] == 1) and np.all(space.high[2] == 1) and np.all(np.isinf(space.high[1]))
    clone = pickle.loads(pickle.dumps(env))
    env.close()
    obs, _ = clone.reset(seed=0)
    for _ in range(3):
        obs, *_ = clone.step(np.array([0.5, 0.0, 0.0], np.float32))
    assert obs in clone.observation_space and clone.unwrapped.session is not None
    clone.close()
    with pytest.raises(TypeError, match="make_map_env"):
        pickle.dumps(
            TraversabilityObservation(
                Go2TerrainEnv("quick", capture_frames=True),
                TraversabilityPipeline(make_backbone("texture"), tiny_model()),
            )
        )


def test_a_refused_map_wrapper_closes_the_env_it_built(model_path):
    """make_map_env builds the env before the wrapper checks its arguments: a refusal closes it."""
    import pybullet as p

    def clients():
        return [i for i in range(64) if p.getConnectionInfo(i)["isConnected"]]

    before = clients()
    with pytest.raises(ValueError, match="size"):
        make_map_env(model_path, scenario="quick", map_size=0)
    assert clients() == before
