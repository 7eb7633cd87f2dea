"""Realised-force GRF option: the leg's joint torques minus its own dynamics (pinocchio RNEA).

The paper's estimator (:mod:`traversability.contacts.grf`, Eq. paper_damped_grf) maps the measured
joint torques through the leg Jacobian. In our stance controller the torque is pure
feed-forward (``tau = -J^T R^T f_QP``), so that estimate returns the stance QP's command,
not the force the ground really delivered: whatever part of the command the ground cannot
take (a foot sliding on low friction) goes into accelerating the leg and the body. This
option removes the leg's dynamics first. The floating-base equations of motion

    M(q) a + h(q, v) = S^T tau + sum_i J_c,i^T F_i

restricted to the three rows of leg ``i`` (only foot ``i`` depends on that leg's joints,
and d(foot in world)/d(leg joints) = R J_leg) give ``J_leg^T F_i,base = (M a + h)_leg - tau_leg``,
so with the contact torque

    tau_c = tau_leg - (M(q) a + h(q, v))_leg        (rows of leg i; RNEA gives M a + h)

the paper's own damped inverse applies unchanged: ``F_base = -J (J^T J + mu^2 I)^-1 tau_c``
(:func:`traversability.contacts.grf.damped_grf_base`). The sign is the one the derivation fixes,
not a choice. The accelerations ``a`` (base twist in the base frame and joint rates) are
backward differences of consecutive samples; the first sample after :meth:`reset` gives
NaN. ``h`` holds gravity, Coriolis and centrifugal terms. This is an option beside the
paper's estimator (``ContactTrackerConfig.grf_estimator``), never the default.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from common.fastnp import all_finite
from traversability.contacts.grf import GrfConfig, _damped_grf, _kernels, damped_grf_compiled, load_compiled_grf
from traversability.contacts.proprio import JOINT_NAMES, ProprioSample

#: the previous velocity the kernel is given when there is none (it reads it only with ``has_prev``)
_NO_VELOCITY = np.zeros(18)


class LegDynamicsGrf:
    """Per-leg realised ground force from torques minus the leg's dynamics (module docstring).

    ``urdf_path`` is the robot's URDF (floating base added here); its 12 joints must be
    named ``<FL|FR|RL|RR>_<hip|thigh|calf>_joint`` in the order of ``JOINT_NAMES``.
    """

    def __init__(self, urdf_path: str, config: GrfConfig = GrfConfig()) -> None:
        import pinocchio as pin

        self._pin = pin
        self.model = pin.buildModelFromUrdf(str(urdf_path), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        names = tuple(self.model.names[2:])
        expected = tuple(f"{n}_joint" for n in JOINT_NAMES)
        if names != expected:
            raise ValueError(f"LegDynamicsGrf: URDF joint order {names} differs from {expected}")
        self.config = config
        if config.backend == "compiled":  # its kernels now, not in the first sample
            load_compiled_grf()
        self.reset()

    def reset(self) -> None:
        """Forget the previous sample (the next one has no acceleration: NaN forces)."""
        self._prev: Optional[tuple[float, np.ndarray]] = None

    def _velocity(self, sample: ProprioSample, R: np.ndarray) -> np.ndarray:
        """Pinocchio's free-flyer velocity: base twist in the base frame, then the joint rates."""
        return np.concatenate([R.T @ sample.base_lin_vel_odom, R.T @ sample.base_ang_vel_odom, sample.dq])

    def force_base(self, sample: ProprioSample) -> np.ndarray:
        """(4, 3) realised ground-on-foot force per leg in the base frame (N); NaN rows if unknown."""
        if self.config.backend == "compiled":
            return self._force_base_compiled(sample)
        quat = sample.base_quat_odom
        if not (sample.finite("base_quat_odom") and sample.finite("q") and sample.finite("dq")):
            self._prev = None
            return np.full((4, 3), np.nan)
        R = sample.base_rot_odom()
        v = self._velocity(sample, R)
        prev, self._prev = self._prev, (sample.stamp_s, v)
        if prev is None or not all_finite(v) or sample.stamp_s <= prev[0]:
            return np.full((4, 3), np.nan)
        a = (v - prev[1]) / (sample.stamp_s - prev[0])
        # np.linalg.norm of a vector is sqrt(x . x); np.sqrt and math.sqrt are both IEEE sqrt
        # quat and q are finite here and ||quat|| >= 1e-9 (ProprioSample checks it), so q is finite
        # exactly when the base position is
        if not sample.finite("base_pos_odom"):
            return np.full((4, 3), np.nan)
        q = np.concatenate([sample.base_pos_odom, quat / math.sqrt(quat.dot(quat)), sample.q])
        dyn = np.asarray(self._pin.rnea(self.model, self.data, q, v, a))[6:]
        tau_c = (sample.tau - dyn).reshape(4, 3)
        # damped_grf_base without its checks: float64 arrays of the right shapes, a checked config
        finite = sample.finite("foot_jacobians_base") and all_finite(tau_c)
        return _damped_grf(sample.foot_jacobians_base, tau_c, self.config.damping_mu, finite)

    def _force_base_compiled(self, sample: ProprioSample) -> np.ndarray:
        """:meth:`force_base` with ``backend: compiled``: the checks, the rotation, ``v``, ``a`` and
        pinocchio's ``q`` in one kernel (``grf_kernels.realised_state``, the reference's order of
        checks), then the same RNEA and the compiled damped solve (NaN rows where J or tau_c is
        missing); equal to the reference to rounding."""
        prev = self._prev
        has_prev = prev is not None
        kernels = _kernels()
        status, v, a, q = kernels.realised_state(
            sample.base_quat_odom,
            sample.base_pos_odom,
            sample.q,
            sample.dq,
            sample.base_lin_vel_odom,
            sample.base_ang_vel_odom,
            sample.stamp_s,
            prev[1] if has_prev else _NO_VELOCITY,
            prev[0] if has_prev else 0.0,
            has_prev,
        )
        if status == kernels.REALISED_FORGET:
            self._prev = None
            return np.full((4, 3), np.nan)
        self._prev = (sample.stamp_s, v)
        if status == kernels.REALISED_NO_FORCE:
            return np.full((4, 3), np.nan)
        dyn = np.asarray(self._pin.rnea(self.model, self.data, q, v, a))[6:]
        return damped_grf_compiled(sample.foot_jacobians_base, (sample.tau - dyn).reshape(4, 3), self.config.damping_mu)
