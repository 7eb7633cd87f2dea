"""The trot controller's configuration (no simulator import: the experiment tree loads it).

:class:`ControllerConfig` is the ``controller`` key of the experiment tree
(:mod:`scripts.config`) and :class:`envs.session.SessionConfig`'s ``controller``;
:func:`envs.go2.controllers.make_controller` builds the controller it names.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from envs.go2.stance_qp import StanceQPConfig

#: ControllerConfig.backend values: the reference first (the default)
CONTROLLER_BACKENDS: tuple[str, ...] = ("reference", "compiled")


@dataclass(frozen=True)
class ControllerConfig:
    """Gains and limits of the trot controller (SI units; accelerations per unit error).

    body_height_m: base origin above the ground estimate; foot_y_m: lateral foot
    distance from the body axis; kp/kd_*: desired-acceleration gains (1/s^2, 1/s) of the
    base on horizontal position/velocity, height, and attitude (roll, pitch, yaw);
    max_pos_err_m, max_yaw_err_rad: clamps on the integrated command tracking error;
    swing_kp, swing_kd: Cartesian swing gains, N/m and N s/m; raibert_gain_s,
    max_foot_offset_m: landing point rule; max_cmd: |vx|, |vy|, |wz| limits; max_acc:
    ramp limits, m/s^2 and rad/s^2; control_every: physics steps per control tick (the
    joint law runs every step); qp_every: control ticks per stance QP solve;
    contact_band_m: a touchdown is accepted only this close above the foot's ground
    estimate; max_ground_step_m: largest change of a foot's ground estimate per step.
    backend: ``reference`` (:class:`envs.go2.locomotion.TrotController`, whose numbers every report of the
    project comes from) or ``compiled`` (:class:`envs.go2.compiled_controller.CompiledTrotController`:
    the same law with its tick compiled, equal to rounding, not bit for bit); see
    :func:`envs.go2.controllers.make_controller`.
    """

    body_height_m: float = 0.30
    foot_y_m: float = 0.142
    kp_xy: float = 25.0
    kd_xy: float = 12.0
    kp_z: float = 150.0
    kd_z: float = 20.0
    kp_att: tuple[float, float, float] = (200.0, 200.0, 100.0)
    kd_att: tuple[float, float, float] = (20.0, 20.0, 60.0)
    max_pos_err_m: float = 0.05
    max_yaw_err_rad: float = 0.15
    swing_kp: float = 600.0
    swing_kd: float = 15.0
    raibert_gain_s: float = 0.05
    max_foot_offset_m: float = 0.15
    max_cmd: tuple[float, float, float] = (1.0, 0.5, 1.2)
    max_acc: tuple[float, float, float] = (0.5, 0.5, 1.0)
    control_every: int = 2
    qp_every: int = 2
    contact_band_m: float = 0.03
    max_ground_step_m: float = 0.04
    qp: StanceQPConfig = field(default_factory=StanceQPConfig)
    backend: str = "reference"

    def __post_init__(self) -> None:
        if self.backend not in CONTROLLER_BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(CONTROLLER_BACKENDS)}, got {self.backend!r}")
        if not 0.2 <= self.body_height_m <= 0.36:
            raise ValueError(f"body_height_m must be in [0.2, 0.36] m, got {self.body_height_m}")
        if self.control_every < 1:
            raise ValueError(f"control_every must be >= 1, got {self.control_every}")
        if self.qp_every < 1:
            raise ValueError(f"qp_every must be >= 1, got {self.qp_every}")
        if min(self.max_acc) <= 0:
            raise ValueError(f"max_acc must be positive, got {self.max_acc}")
