"""Go2Terrain-v0: spaces, rewards, episode ends, determinism, checkers, vector envs."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest
from gymnasium.utils.env_checker import check_env

import envs  # noqa: F401  (registers the envs)
from envs.go2.camera import CameraConfig
from envs.gym.go2_env import MAX_EPISODE_STEPS, Go2TerrainEnv
from envs.world.scenario import ScenarioError, load_scenario

SMALL_CAM = CameraConfig(width_px=64, height_px=48)


@pytest.fixture(scope="module")
def env():
    e = Go2TerrainEnv("quick")
    yield e
    e.close()


def test_import_envs_is_light_and_registers():
    code = (
        "import sys, envs, gymnasium as gym; "
        "assert 'pybullet' not in sys.modules and 'traversability' not in sys.modules; "
        "assert 'Go2Terrain-v0' in gym.registry and 'Go2TerrainMap-v0' in gym.registry; "
        "assert gym.registry['Go2Terrain-v0'].max_episode_steps == 1800"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_spaces_and_first_observation(env):
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert set(env.observation_space.spaces) == {"proprio", "goal"}
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space
    assert obs["proprio"].shape == (33,)
    np.testing.assert_allclose(obs["proprio"][6:9], [0, 0, -1], atol=1e-3)  # standing level
    scn = env.scenario
    np.testing.assert_allclose(obs["goal"], [scn.goal[0] - scn.start[0], scn.goal[1] - scn.start[1], 0.0], atol=1e-3)
    assert info["touchdowns"] == 0 and info["e_bad_pct"] == 0.0 and info["path_length_m"] == 0.0
    assert info["foot_surfaces"] == ["floor"] * 4
    assert env.dt == pytest.approx(0.1)


def test_gymnasium_check_env_passes():
    e = Go2TerrainEnv("quick")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # unbounded Box warnings
        check_env(e)
    e.close()


def test_gymnasium_check_env_with_camera_and_render():
    e = Go2TerrainEnv("quick", observe_rgb=True, observe_depth=True, camera=SMALL_CAM, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(e)
    obs, _ = e.reset(seed=1)
    assert obs["rgb"].shape == (48, 64, 3) and obs["rgb"].dtype == np.uint8
    assert obs["depth"].shape == (48, 64, 1) and np.all(np.isfinite(obs["depth"]))
    assert len(e.last_frames) == 1
    n_frames = 0
    for _ in range(10):
        e.step(np.zeros(3, np.float32))
        n_frames += len(e.last_frames)
    assert n_frames == 2  # 2 Hz over 1 s
    frame = e.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 1
    e.close()


def test_reset_is_deterministic_after_different_histories(env):
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (8, 3)).astype(np.float32)
    runs = []
    for warmup in (0, 12):
        env.reset(seed=5)
        for a in rng.uniform(-1, 1, (warmup, 3)).astype(np.float32):
            env.step(a)
        obs, _ = env.reset(seed=5)
        traj = [obs["proprio"].copy()]
        for a in actions:
            o, r, *_ = env.step(a)
            traj.append(np.append(o["proprio"], r))
        runs.append(traj)
    for a, b in zip(*runs):
        np.testing.assert_array_equal(a, b)


def test_walk_onto_ice_counts_bad_touchdowns_and_rewards_progress(env):
    obs, info = env.reset(seed=0, options={"start": (2.6, 3.0, 0.0)})
    total = 0.0
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([0.6, 0.0, 0.0], np.float32))
        terms = sum(v for k, v in info.items() if k.startswith("reward_"))
        assert r == pytest.approx(terms)
        total += info["reward_progress"]
        assert not term and not trunc
    assert total > 0
    assert info["touchdowns"] > 8 and info["bad_touchdowns"] > 0
    assert info["e_bad_pct"] == pytest.approx(100.0 * info["bad_touchdowns"] / info["touchdowns"])
    assert "ice" in info["foot_surfaces"]
    assert 0.5 < info["path_length_m"] < 2.5


def test_success_at_goal_terminates_with_bonus(env):
    env.reset(seed=0, options={"start": env.scenario.goal})
    _, r, term, trunc, info = env.step(np.zeros(3, np.float32))
    assert term and not trunc and info["is_success"] and not info["fallen"]
    assert info["reward_success"] == env.success_bonus


def test_fall_terminates_with_penalty(env):
    env.reset(seed=0)
    s = env.session
    pos, _ = p.getBasePositionAndOrientation(s.robot.body_id, physicsClientId=s.client_id)
    p.resetBasePositionAndOrientation(
        s.robot.body_id, [pos[0], pos[1], 0.3], p.getQuaternionFromEuler([np.pi, 0, 0]), physicsClientId=s.client_id
    )
    _, r, term, _, info = env.step(np.zeros(3, np.float32))
    assert term and info["fallen"] and not info["is_success"]
    assert info["reward_fall"] == -env.fall_penalty


def test_random_start_by_seed():
    e = Go2TerrainEnv("quick", start_xy_noise_m=0.5, start_yaw_noise_rad=0.5)
    poses = [np.asarray(e.reset(seed=s)[1]["base_pose"]) for s in (1, 1, 2)]
    e.close()
    np.testing.assert_allclose(poses[0], poses[1])
    assert np.abs(poses[0] - poses[2]).max() > 1e-3
    start = np.asarray(load_scenario("quick").start)
    assert np.all(np.abs(poses[0][:2] - start[:2]) <= 0.5 + 0.02)


def test_make_with_scenario_file_and_errors(tmp_path):
    src = load_scenario("quick").source
    assert src == "builtin:quick"
    from importlib import resources

    path = tmp_path / "mine.yaml"
    path.write_text((resources.files("envs") / "scenarios" / "quick.yaml").read_text())
    e = gym.make("Go2Terrain-v0", scenario=str(path), max_episode_steps=3)
    e.reset(seed=0)
    ends = [e.step(np.zeros(3, np.float32))[3] for _ in range(3)]
    assert ends == [False, False, True]
    e.close()
    with pytest.raises(ScenarioError):
        gym.make("Go2Terrain-v0", scenario=str(tmp_path / "missing.yaml"))
    with pytest.raises(ValueError, match="render_mode"):
        Go2TerrainEnv("quick", render_mode="human")
    with pytest.raises(ValueError, match="command_limits"):
        Go2TerrainEnv("quick", command_limits=(1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="exceed the gait controller's command limits"):
        Go2TerrainEnv("quick", command_limits=(2.0, 0.5, 1.2))  # half the action would be clipped there
    assert MAX_EPISODE_STEPS * 0.1 == pytest.approx(180.0)


def test_render_fps_is_the_step_rate():
    """RecordVideo takes its frame rate from metadata["render_fps"]: 1 / dt, per instance."""
    fast = Go2TerrainEnv("quick", frame_skip=10)
    assert fast.metadata["render_fps"] == 25 and Go2TerrainEnv.metadata["render_fps"] == 10
    fast.close()


def test_make_by_module_prefix_and_record_episode_statistics():
    e = gym.wrappers.RecordEpisodeStatistics(gym.make("envs:Go2Terrain-v0", max_episode_steps=4))
    e.reset(seed=0)
    for _ in range(4):
        *_, trunc, info = e.step(np.array([0.5, 0, 0], np.float32))
    assert trunc and info["episode"]["l"] == 4
    e.close()


def test_async_vector_env_steps_and_resets():
    venv = gym.vector.AsyncVectorEnv([lambda: gym.make("Go2Terrain-v0", max_episode_steps=3)] * 2)
    try:
        obs, _ = venv.reset(seed=[0, 1])
        assert obs["proprio"].shape == (2, 33)
        for _ in range(4):  # passes the time limit: the vector env resets the copies itself
            obs, r, term, trunc, info = venv.step(np.zeros((2, 3), np.float32))
        assert r.shape == (2,) and obs["goal"].shape == (2, 3)
        venv.reset(seed=[2, 3])
    finally:
        venv.close()


def test_stable_baselines3_check_env():
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    e = Go2TerrainEnv("quick", observe_rgb=True, camera=CameraConfig(width_px=64, height_px=64))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb3_env_checker.check_env(e, warn=True)
    e.close()


def test_the_compiled_controller_backend_steps_the_same_episode_to_rounding():
    """``controller_backend="compiled"`` walks the reference's episode (flat start of ``quick``,
    a fixed forward command for 2 s) to within 1 mm; the backend pickles with the env and an
    unknown one is refused by name."""
    import pickle

    action = np.array([0.5, 0.0, 0.0], dtype=np.float32)
    ends = {}
    for backend in ("reference", "compiled"):
        e = Go2TerrainEnv("quick", controller_backend=backend)
        try:
            e.reset(seed=0)
            for _ in range(20):
                _, _, term, trunc, info = e.step(action)
                assert not (term or trunc)
            ends[backend] = np.array(info["base_pose"])
            assert (
                type(e.session.controller).__name__
                == {"reference": "TrotController", "compiled": "CompiledTrotController"}[backend]
            )
            if backend == "compiled":
                clone = pickle.loads(pickle.dumps(e))
                assert type(clone.session.controller).__name__ == "CompiledTrotController"
                clone.close()
        finally:
            e.close()
    np.testing.assert_allclose(ends["compiled"], ends["reference"], rtol=0, atol=1e-3)
    with pytest.raises(ValueError, match="controller_backend must be one of"):
        Go2TerrainEnv("quick", controller_backend="fortran")
