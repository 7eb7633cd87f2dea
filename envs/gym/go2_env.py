"""``Go2Terrain-v0``: a Gymnasium environment where the simulated Go2 walks to a goal over
terrain whose friction it cannot see directly.

The agent commands base velocities; the trot controller of :mod:`envs.go2.locomotion` turns
them into joint torques inside the step (50 physics steps of 2 ms per env step).

The env pickles by its constructor arguments (``gymnasium.utils.EzPickle``): unpickling
builds a fresh simulation, so a pickled env steps in another process (PyBullet state itself
cannot be pickled; call ``reset`` after unpickling).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p
from gymnasium.utils import EzPickle

from common.angles import wrap_angle
from common.exposure import Exposure
from envs.go2.camera import CameraConfig, CameraFrame
from envs.go2.kinematics import nominal_q
from envs.go2.locomotion import CONTROLLER_BACKENDS, ControllerConfig
from envs.go2.robot import RobotState
from envs.gym.action_space import action_space, checked_command_limits, command_of
from envs.gym.chase_camera import chase_camera, chase_view, step_rate_fps
from envs.gym.observation_space import observation_space
from envs.gym.start_pose import sample_start
from envs.session import Go2Session, SessionConfig, yaw_of
from envs.world.scenario import Scenario, load_scenario

#: paper's success tolerances (DESIGN.md, trials)
SUCCESS_POS_M = 0.2
SUCCESS_YAW_RAD = 0.25
#: 180 s at 0.1 s per step
MAX_EPISODE_STEPS = 1800

#: the base may come this close to the world's edge; beyond it the episode terminates
WORLD_MARGIN_M = 0.3
#: the reward's terms, reported in ``info`` (zero at ``reset``)
REWARD_TERMS = ("reward_progress", "reward_bad_touchdown", "reward_fall", "reward_out_of_world", "reward_success")


class Go2TerrainEnv(gym.Env, EzPickle):
    """Walk a simulated Unitree Go2 (PyBullet, trot controller inside) to a goal pose while
    keeping its feet off unfavourable (slippery) ground.

    ## Action space
    ``Box(-1, 1, (3,), float32)``, scaled by ``command_limits`` to the base-frame velocity
    command of the gait controller (which ramps towards it with its acceleration limits). The
    limits may be lower than the defaults, not higher: the defaults are the controller's own
    command limits (``ControllerConfig.max_cmd``), where it clips.

    | Num | Action                          | Default limit | Unit  |
    |-----|---------------------------------|---------------|-------|
    | 0   | forward velocity vx             | 1.0           | m/s   |
    | 1   | lateral velocity vy (left +)    | 0.5           | m/s   |
    | 2   | yaw rate wz (counter-clockwise) | 1.2           | rad/s |

    One step holds the command for ``frame_skip`` control ticks of 4 ms (0.1 s by default).

    ## Observation space
    A ``Dict``:

    | Key       | Shape       | dtype   | Content (units)                                                  |
    |-----------|-------------|---------|------------------------------------------------------------------|
    | `proprio` | (33,)       | float32 | [0:3] base linear velocity, base frame (m/s); [3:6] base angular  |
    |           |             |         | velocity, base frame (rad/s); [6:9] gravity direction in the base |
    |           |             |         | frame (unit vector, in [-1, 1]); [9:21] joint angles minus the    |
    |           |             |         | nominal stand (rad, legs FL FR RL RR x hip thigh calf); [21:33]   |
    |           |             |         | joint velocities (rad/s). Bounds: +-inf except the gravity part   |
    | `goal`    | (3,)        | float32 | goal in the base's yaw frame: dx, dy (m), dyaw in [-pi, pi) (rad)|
    |           |             |         | dx, dy within the world's diagonal                               |
    | `rgb`     | (H, W, 3)   | uint8   | body camera image, only with ``observe_rgb=True``                |
    | `depth`   | (H, W, 1)   | float32 | body camera z-depth (m), clipped to [0, far_m] (no return = far_m), |
    |           |             |         | only with ``observe_depth=True``                                  |

    The camera renders at ``camera.rate_hz`` (2 Hz); in between, ``rgb``/``depth`` hold the
    latest frame. The frames captured during the last step (and at reset) are in
    :attr:`last_frames` for wrappers (e.g. :class:`envs.gym.wrappers.TraversabilityObservation`).

    ## Rewards
    ``reward`` is the sum of the five terms in ``info``, each with its sign (penalties are
    negative), i.e. ``progress - bad_touchdown_penalty x bad touchdowns - fall_penalty x
    [fall or out of world] + success_bonus x [success]``:

    * ``reward_progress``: ``progress_weight`` x (decrease of the distance to the goal, m)
      + ``yaw_progress_weight`` x (decrease of |yaw error|, rad);
    * ``reward_bad_touchdown``: ``-bad_touchdown_penalty`` per foot touchdown (swing ->
      stance of the gait controller) whose point lies on an unfavourable surface;
    * ``reward_fall``: ``-fall_penalty`` once, at a fall;
    * ``reward_out_of_world``: ``-fall_penalty`` once, when the base leaves the world;
    * ``reward_success``: ``success_bonus`` once, at success.

    ## Episode end
    Terminated on a fall (base below 0.15 m above the ground or |roll|, |pitch| > 1 rad), when
    the base leaves the world (comes within ``WORLD_MARGIN_M`` = 0.3 m of its edge; charged
    ``fall_penalty`` as ``reward_out_of_world``) or on success (position error <= 0.2 m and
    yaw error <= 0.25 rad); ``info["reason"]`` is then ``"fall"``, ``"out_of_world"`` or
    ``"success"`` (``None`` while the episode runs). Truncated after 1800 steps
    (``max_episode_steps`` at registration): 180 s at the default ``frame_skip``, and
    ``1800 x frame_skip x 4 ms`` otherwise. ``metadata["render_fps"]`` is the instance's
    step rate, ``1 / dt``, so a recorded video plays in real time.

    ## Info
    ``distance_m``, ``yaw_error_rad``, ``is_success``, ``fallen``, ``touchdowns``,
    ``bad_touchdowns``, ``e_bad_pct`` (% of touchdowns on unfavourable ground so far; 0
    before the first), ``path_length_m`` (planar base path so far), ``foot_surfaces`` (the
    surface name under each foot, FL FR RL RR), ``base_pose`` (x, y, yaw), ``reason`` (why
    the episode terminated, else ``None``), the reward terms.

    ## Arguments
    ``scenario``: a built-in name (``quick``, ``paper_sim``, ``stream``), a YAML path or a
    :class:`~envs.world.scenario.Scenario`. ``start_xy_noise_m`` / ``start_yaw_noise_rad``: half
    widths of a uniform random start around the scenario's start, drawn from
    ``np_random`` (0: the fixed start). ``capture_frames``: run the body camera without
    putting images into the observation (the map wrapper sets it). ``camera``: the
    body camera's :class:`~envs.go2.camera.CameraConfig`. ``render_mode="rgb_array"``: a
    third-person chase view, uint8 (``height``, ``width``, 3), 240 x 320 by default (works
    with ``gymnasium.wrappers.RecordVideo``, which needs ``moviepy``: the ``rl`` extra).
    ``controller_backend``: the trot controller, ``"reference"`` or ``"compiled"`` (the same
    control law compiled with numba, :mod:`envs.go2.compiled_controller`: about twice as fast
    per control tick, equal to rounding, so episodes differ from the reference's as runs from
    nearby states do).

    ## Version history
    * v0: initial version; pickles by constructor arguments (EzPickle); terminates with
      ``info["reason"]`` when the robot falls, leaves the world or succeeds; finite
      observation bounds where known (gravity direction, goal); ``width`` / ``height`` of
      the chase view; ``controller_backend`` (default ``"reference"``: unchanged episodes);
      ``command_limits`` above the controller's refused; ``render_fps`` follows ``frame_skip``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | Path | Scenario = "quick",
        *,
        frame_skip: int = 25,
        command_limits: tuple[float, float, float] = (1.0, 0.5, 1.2),
        progress_weight: float = 10.0,
        yaw_progress_weight: float = 1.0,
        bad_touchdown_penalty: float = 0.2,
        fall_penalty: float = 10.0,
        success_bonus: float = 10.0,
        start_xy_noise_m: float = 0.0,
        start_yaw_noise_rad: float = 0.0,
        observe_rgb: bool = False,
        observe_depth: bool = False,
        capture_frames: bool = False,
        camera: CameraConfig | None = None,
        render_mode: str | None = None,
        width: int = 320,
        height: int = 240,
        controller_backend: str = "reference",
    ) -> None:
        EzPickle.__init__(
            self,
            scenario,
            frame_skip=frame_skip,
            command_limits=command_limits,
            progress_weight=progress_weight,
            yaw_progress_weight=yaw_progress_weight,
            bad_touchdown_penalty=bad_touchdown_penalty,
            fall_penalty=fall_penalty,
            success_bonus=success_bonus,
            start_xy_noise_m=start_xy_noise_m,
            start_yaw_noise_rad=start_yaw_noise_rad,
            observe_rgb=observe_rgb,
            observe_depth=observe_depth,
            capture_frames=capture_frames,
            camera=camera,
            render_mode=render_mode,
            width=width,
            height=height,
            controller_backend=controller_backend,
        )
        if controller_backend not in CONTROLLER_BACKENDS:
            raise ValueError(f"controller_backend must be one of {CONTROLLER_BACKENDS}, got {controller_backend!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if int(frame_skip) < 1:
            raise ValueError(f"frame_skip must be >= 1, got {frame_skip}")
        limits = checked_command_limits(command_limits)
        if start_xy_noise_m < 0 or start_yaw_noise_rad < 0:
            raise ValueError("start_xy_noise_m and start_yaw_noise_rad must be >= 0")
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        self.frame_skip = int(frame_skip)
        self.command_limits = limits
        self.progress_weight = float(progress_weight)
        self.yaw_progress_weight = float(yaw_progress_weight)
        self.bad_touchdown_penalty = float(bad_touchdown_penalty)
        self.fall_penalty = float(fall_penalty)
        self.success_bonus = float(success_bonus)
        self.start_xy_noise_m = float(start_xy_noise_m)
        self.start_yaw_noise_rad = float(start_yaw_noise_rad)
        self.observe_rgb, self.observe_depth = bool(observe_rgb), bool(observe_depth)
        self.render_mode = render_mode
        if int(width) < 1 or int(height) < 1:
            raise ValueError(f"width and height must be >= 1, got {width}, {height}")
        self._chase = chase_camera(width, height)
        use_camera = self.observe_rgb or self.observe_depth or bool(capture_frames)
        self.camera_config = camera or CameraConfig()
        # no foot-force sensor: nothing in the env reads it (observations are joint and base
        # states), and sampling it cost ~10 % of a step; the physics and controller are the same
        self.session = Go2Session(
            self.scenario,
            SessionConfig(
                controller=ControllerConfig(backend=controller_backend),
                camera=self.camera_config if use_camera else None,
                foot_sensor=None,
            ),
        )
        self.control_dt_s = self.session.control_dt_s
        self.dt = self.control_dt_s * self.frame_skip
        self.metadata = {**type(self).metadata, "render_fps": step_rate_fps(self.dt)}
        # Bit-exact episodes whatever came before: overlapping pairs in a deterministic
        # order, and one snapshot of the freshly built world that every reset restores.
        p.setPhysicsEngineParameter(deterministicOverlappingPairs=1, physicsClientId=self.session.client_id)
        self._snapshot = p.saveState(physicsClientId=self.session.client_id)
        self.session.reset(self.scenario.start)  # a valid state before the first reset()
        self._nominal_q = nominal_q()

        self.action_space = action_space()
        self.observation_space = observation_space(
            self.scenario.size, self.camera_config, self.observe_rgb, self.observe_depth
        )

        self.last_frames: list[CameraFrame] = []
        self._frame: CameraFrame | None = None
        self._episode_t_s = 0.0
        self._next_frame_s = 0.0
        self._reset_counters()

    # ------------------------------------------------------------------ state helpers
    def _reset_counters(self) -> None:
        self._exposure = Exposure()  # E_bad and L, counted as everywhere else
        self._exposure.start(0.0, 0.0)
        self._prev_dist = 0.0
        self._prev_yaw_err = 0.0

    @property
    def state(self) -> RobotState:
        """The robot state of the last step: read at the start of its last control tick, one
        tick (4 ms) before the step's end. The observation and the episode checks use it."""
        return self.session.state

    @property
    def base_pose(self) -> tuple[float, float, float]:
        """Current base pose (x, y, yaw) in odom, m and rad."""
        s = self.session.state
        return float(s.base_pos[0]), float(s.base_pos[1]), yaw_of(s)

    @property
    def goal(self) -> tuple[float, float, float]:
        return self.scenario.goal

    def _goal_error(self) -> tuple[float, float, float]:
        x, y, yaw = self.base_pose
        gx, gy, gyaw = self.scenario.goal
        c, s = math.cos(yaw), math.sin(yaw)
        dxw, dyw = gx - x, gy - y
        return c * dxw + s * dyw, -s * dxw + c * dyw, wrap_angle(gyaw - yaw)

    def _capture(self) -> None:
        s = self.session.state
        frame = self.session.camera.capture(s.stamp_s, s.base_pos, s.base_quat)
        self.last_frames.append(frame)
        self._frame = frame
        self._next_frame_s += 1.0 / self.camera_config.rate_hz

    def _get_obs(self) -> dict[str, np.ndarray]:
        s = self.session.state
        R = s.rot
        proprio = np.concatenate(
            [R.T @ s.base_lin_vel, R.T @ s.base_ang_vel, R.T @ np.array([0.0, 0.0, -1.0]), s.q - self._nominal_q, s.dq]
        ).astype(np.float32)
        obs = {"proprio": proprio, "goal": np.asarray(self._goal_error(), dtype=np.float32)}
        if self.observe_rgb:
            obs["rgb"] = self._frame.rgb.copy()
        if self.observe_depth:
            far = self.camera_config.far_m
            d = np.nan_to_num(self._frame.depth_m, posinf=far)
            obs["depth"] = np.clip(d, 0.0, far).astype(np.float32)[:, :, None]
        return obs

    def _foot_surfaces(self) -> list[str]:
        f = self.session.state.foot_pos
        return [str(n) for n in self.session.ground_truth.surface_at(f[:, 0], f[:, 1])]

    def _in_world(self) -> bool:
        x, y = (float(v) for v in self.session.state.base_pos[:2])
        sx, sy = self.scenario.size
        m = WORLD_MARGIN_M
        return m <= x <= sx - m and m <= y <= sy - m

    def _info(self, terms: dict[str, float], success: bool, fallen: bool, reason: str | None = None) -> dict[str, Any]:
        dx, dy, dyaw = self._goal_error()
        ex = self._exposure
        info = {
            "distance_m": math.hypot(dx, dy),
            "yaw_error_rad": abs(dyaw),
            "is_success": bool(success),
            "fallen": bool(fallen),
            "touchdowns": ex.touchdowns,
            "bad_touchdowns": ex.bad_touchdowns,
            "e_bad_pct": ex.e_bad_pct,
            "path_length_m": ex.path_length_m,
            "foot_surfaces": self._foot_surfaces(),
            "base_pose": np.asarray(self.base_pose),
            "reason": reason,
        }
        info.update(terms)
        return info

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Restore the world, stand the robot at the (possibly randomised) start.

        ``options={"start": (x, y, yaw)}`` overrides the start pose."""
        super().reset(seed=seed)
        p.restoreState(stateId=self._snapshot, physicsClientId=self.session.client_id)
        if options and options.get("start") is not None:
            start = tuple(float(v) for v in options["start"])
            if len(start) != 3:
                raise ValueError(f"options['start'] must be (x, y, yaw), got {options['start']}")
        else:
            start = sample_start(self.scenario, self.start_xy_noise_m, self.start_yaw_noise_rad, self.np_random)
        self.session.reset(start)
        self.session.restart_fall_check()  # the fall check's phase restarts with the episode
        self._reset_counters()
        self._exposure.start(*self.session.state.base_pos[:2])
        dx, dy, dyaw = self._goal_error()
        self._prev_dist, self._prev_yaw_err = math.hypot(dx, dy), abs(dyaw)
        self._episode_t_s = 0.0
        self._next_frame_s = 0.0
        self.last_frames = []
        self._frame = None
        if self.session.camera is not None:
            self._capture()
        return self._get_obs(), self._info(dict.fromkeys(REWARD_TERMS, 0.0), False, False)

    def step(self, action):
        cmd = command_of(action, self.command_limits)
        self.session.set_command(float(cmd[0]), float(cmd[1]), float(cmd[2]))
        self.last_frames = []
        gt = self.session.ground_truth
        gait = self.session.gait
        fallen = False
        bad = 0
        for _ in range(self.frame_skip):
            tick = self.session.tick(want_frame=False)
            self._episode_t_s += self.control_dt_s
            if gait.any_touchdown:
                td = gait.touchdown_event
                feet = tick.state.foot_pos[td]
                n_bad = int(np.count_nonzero(~np.asarray(gt.favorable_at(feet[:, 0], feet[:, 1]), dtype=bool)))
                self._exposure.add_touchdowns(int(td.sum()), n_bad)
                bad += n_bad
            x, y, _ = tick.state.base_pos.tolist()  # the same values as plain floats
            self._exposure.add_position(x, y)
            if self.session.camera is not None and self._episode_t_s + 1e-9 >= self._next_frame_s:
                self._capture()
            if tick.fallen:
                fallen = True
                break
        if not fallen:
            fallen = self.session.robot.is_fallen(self.session.state)
        dx, dy, dyaw = self._goal_error()
        dist, yaw_err = math.hypot(dx, dy), abs(dyaw)
        left = not fallen and not self._in_world()
        success = (not fallen) and (not left) and dist <= SUCCESS_POS_M and yaw_err <= SUCCESS_YAW_RAD
        terms = {
            "reward_progress": self.progress_weight * (self._prev_dist - dist)
            + self.yaw_progress_weight * (self._prev_yaw_err - yaw_err),
            "reward_bad_touchdown": -self.bad_touchdown_penalty * bad,
            "reward_fall": -self.fall_penalty if fallen else 0.0,
            "reward_out_of_world": -self.fall_penalty if left else 0.0,
            "reward_success": self.success_bonus if success else 0.0,
        }
        self._prev_dist, self._prev_yaw_err = dist, yaw_err
        reward = float(sum(terms.values()))
        reason = "fall" if fallen else "out_of_world" if left else "success" if success else None
        return (self._get_obs(), reward, reason is not None, False, self._info(terms, success, fallen, reason))

    def render(self) -> np.ndarray | None:
        """Third-person chase view (uint8 (height, width, 3)) with ``render_mode="rgb_array"``."""
        if self.render_mode != "rgb_array":
            return None
        return chase_view(self.session.client_id, self.session.state.base_pos, self.base_pose[2], self._chase)

    def close(self) -> None:
        if getattr(self, "session", None) is not None:
            self.session.close()
            self.session = None
