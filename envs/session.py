"""One simulated Go2 in one scenario: world, robot, trot controller and body camera, with rates.

:class:`Go2Session` is the sim side of every closed loop (``collect``, ``map``, ``trials``,
the Gymnasium envs). Each :meth:`Go2Session.tick` advances physics to the next control
tick of the gait controller (``SimConfig.time_step_s * ControllerConfig.control_every``,
4 ms by default) and returns a :class:`Tick` with the robot state, plus a camera frame when
one is due (``CameraConfig.rate_hz``, 2 Hz by default; the frame is rendered at the tick's
state, so its stamp is exact). :func:`proprio_mapping` turns a state into the plain mapping
that ``traversability.contacts.proprio.ProprioSample.from_mapping`` takes, so ``envs`` never
imports ``traversability``. With a foot-force sensor (``SessionConfig.foot_sensor``, see
:mod:`envs.go2.foot_sensor`) every tick also carries the sensor's report, sampled at
the instant of the tick's state and delivered with the sensor's latency.

The session owns the lifecycle around the controller: :meth:`Go2Session.reset` starts an
episode, :meth:`Go2Session.tick` steps the physics through the controller, and every
``SessionConfig.fall_check_every`` control ticks checks for a fall
(:meth:`~envs.go2.robot.Go2Robot.is_fallen`: base height below 0.15 m or |roll|, |pitch|
above 1 rad), which is counted, logged and reported in every tick until
:meth:`Go2Session.recover` puts the robot back on its feet where it fell (an
"intervention", which trials count as failure). The world is a scenario's, or a flat plane
(:func:`envs.world.terrain.build_flat_world`, passed as ``world`` with no scenario).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from envs.go2.camera import BodyCamera, CameraConfig, CameraFrame
from envs.go2.controllers import make_controller
from envs.go2.foot_sensor import FootForceReading, FootForceSensorConfig, make_foot_sensor
from envs.go2.locomotion import ControllerConfig
from envs.go2.robot import Go2Robot, RobotState
from envs.world.scenario import Scenario
from envs.world.sim import SimConfig, configure
from envs.world.terrain import TerrainConfig, World, build_world


@dataclass(frozen=True)
class SessionConfig:
    """Physics, controller, camera and foot-sensor settings; ``None`` runs without that device.

    ``fall_check_every``: control ticks between two fall checks (5 = 50 Hz at 250 Hz ticks)."""

    sim: SimConfig = SimConfig()
    controller: ControllerConfig = ControllerConfig()
    camera: CameraConfig | None = CameraConfig()
    terrain: TerrainConfig = TerrainConfig()
    foot_sensor: FootForceSensorConfig | None = FootForceSensorConfig()
    fall_check_every: int = 5

    def __post_init__(self) -> None:
        if self.fall_check_every < 1:
            raise ValueError(f"fall_check_every must be >= 1, got {self.fall_check_every}")


@dataclass(frozen=True)
class Tick:
    state: RobotState
    frame: CameraFrame | None
    fallen: bool
    foot_force: FootForceReading | None = None


def proprio_mapping(state: RobotState, foot_force: FootForceReading | None = None) -> dict:
    """The fields of ``ProprioSample`` from a robot state (odom = the simulator's world frame)
    and, when given, the foot-force sensor's report (force, contact flags, measurement time)."""
    out = {
        "stamp_s": state.stamp_s,
        "q": state.q,
        "dq": state.dq,
        "tau": state.tau,
        "base_pos_odom": state.base_pos,
        "base_quat_odom": state.base_quat,
        "base_lin_vel_odom": state.base_lin_vel,
        "base_ang_vel_odom": state.base_ang_vel,
        "foot_pos_odom": state.foot_pos,
        "foot_jacobians_base": state.foot_jacobians_base,
    }
    if foot_force is not None:
        out.update(
            contact_flags=foot_force.contact, foot_force=foot_force.force_n, foot_force_stamp_s=foot_force.stamp_s
        )
    return out


def yaw_of(state: RobotState) -> float:
    R = state.rot
    return math.atan2(R[1, 0], R[0, 0])


log = logging.getLogger(__name__)


class Go2Session:
    """World + Go2 + trot controller + body camera for one scenario (or a flat ``world``).

    ``falls`` counts fall events since :meth:`reset` (logged as warnings); ``fallen`` is
    True from a fall until :meth:`recover` or :meth:`reset`.
    """

    def __init__(
        self, scenario: Scenario | None, config: SessionConfig = SessionConfig(), world: World | None = None
    ) -> None:
        if scenario is None and world is None:
            raise ValueError("Go2Session needs a scenario or a world")
        self.scenario = scenario
        self.config = config
        self.world = world if world is not None else build_world(scenario, config=config.terrain)
        self.client_id = self.world.client_id
        configure(self.client_id, config.sim)
        self.robot = Go2Robot(self.client_id, config.sim.time_step_s, ground_height=self._ground_height)
        self.controller = make_controller(self.robot, config.controller)
        self.falls = 0
        self.fallen = False
        self._fall_ticks = 0  # control ticks since the fall check's phase began
        self.camera = BodyCamera(self.client_id, config.camera) if config.camera is not None else None
        self.foot_sensor = make_foot_sensor(self.robot, config.foot_sensor)
        self.control_dt_s = config.sim.time_step_s * config.controller.control_every
        self._next_frame_s = 0.0
        self.interventions = 0
        self._state: RobotState | None = None
        self._saved_state: int | None = None

    def _ground_height(self, x: float, y: float) -> float:
        """Terrain height under (x, y), m (a method, not a local lambda, so nothing here blocks pickling)."""
        return float(self.world.ground_truth.height_at(x, y))

    @property
    def ground_truth(self):
        return self.world.ground_truth

    @property
    def state(self) -> RobotState:
        if self._state is None:
            raise RuntimeError("call Go2Session.reset() first")
        return self._state

    @property
    def time_s(self) -> float:
        return self.state.stamp_s

    def reset(self, pose: tuple[float, float, float] | None = None) -> RobotState:
        """Stand the robot at ``pose`` (x, y, yaw; default: the scenario's start, or the origin
        of a flat world); time restarts at 0, and so do the fall and intervention counts."""
        if pose is None:
            pose = self.scenario.start if self.scenario is not None else (0.0, 0.0, 0.0)
        x, y, yaw = pose
        self._state = self.robot.reset(float(x), float(y), float(yaw))
        self.controller.reset()
        self.fallen = False
        self.falls = 0
        self.interventions = 0
        self._next_frame_s = 0.0
        if self.foot_sensor is not None:
            self.foot_sensor.reset()
        return self._state

    @property
    def gait(self):
        """The trot controller's gait clock (touchdown and liftoff events of the last tick)."""
        return self.controller.gait

    def restart_fall_check(self) -> None:
        """Restart the fall check's phase (every ``fall_check_every`` ticks) from this tick."""
        self._fall_ticks = 0

    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Base-frame velocity command (m/s, m/s, rad/s) for the gait controller."""
        self.controller.set_command(vx, vy, wz)

    def tick(self, want_frame: bool = True) -> Tick:
        """Advance to the next control tick; a camera frame comes with it when one is due."""
        every = self.config.controller.control_every
        # the sensor samples the contacts of the physics state that this tick's state is read from
        reading = self.foot_sensor.sample() if self.foot_sensor is not None else None
        for _ in range(every):  # physics steps; the first one is the control tick
            s = self.controller.step()
            if s is not None:
                self._check_fall(s)
        self._state = self.controller.state
        frame = None
        if want_frame and self.camera is not None and self._state.stamp_s + 1e-9 >= self._next_frame_s:
            frame = self.camera.capture(self._state.stamp_s, self._state.base_pos, self._state.base_quat)
            self._next_frame_s += 1.0 / self.config.camera.rate_hz
            while self._next_frame_s <= self._state.stamp_s:
                self._next_frame_s += 1.0 / self.config.camera.rate_hz
        return Tick(self._state, frame, self.fallen, reading)

    def _check_fall(self, s: RobotState) -> None:
        """Every ``fall_check_every`` control ticks: a new fall is counted and logged."""
        self._fall_ticks += 1
        if self._fall_ticks % self.config.fall_check_every == 0 and self.robot.is_fallen(s):
            if not self.fallen:
                self.falls += 1
                log.warning("Go2 fell at t=%.2f s, base at %s", s.stamp_s, np.round(s.base_pos, 3))
            self.fallen = True

    def recover(self) -> RobotState:
        """Put a fallen robot back on its feet where it is (counts an intervention).

        Time keeps running: the robot's clock continues from the fall."""
        s = self.state
        self.interventions += 1
        self.robot.reset(float(s.base_pos[0]), float(s.base_pos[1]), yaw_of(s), keep_clock=True)
        self.controller.reset()
        self.fallen = False
        if self.foot_sensor is not None:
            self.foot_sensor.reset()
        self._state = self.controller.state
        return self._state

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> "Go2Session":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
