"""Go2 leg kinematics and statics on pinocchio (no pybullet, usable on a real robot).

Frames: ``base`` is the URDF base link (x forward, y left, z up). Joint order everywhere
is FL, FR, RL, RR x (hip, thigh, calf): 12 joints. Lengths in metres, angles in radians,
torques in N m.

The model is the fixed-base tree of ``envs/assets/go2.urdf``: foot positions and
Jacobians come out directly in the base frame; gravity torques rotate gravity into the
base frame, which is the static load of the legs on a base held with that orientation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from common.angles import wrap_angle

LEG_NAMES: tuple[str, ...] = ("FL", "FR", "RL", "RR")
JOINT_KINDS: tuple[str, ...] = ("hip", "thigh", "calf")
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{kind}_joint" for leg in LEG_NAMES for kind in JOINT_KINDS)
FOOT_LINK_NAMES: tuple[str, ...] = tuple(f"{leg}_foot" for leg in LEG_NAMES)

#: (s_x, s_y) per leg: +1 front / -1 rear, +1 left / -1 right
LEG_SIGNS: tuple[tuple[int, int], ...] = ((1, 1), (1, -1), (-1, 1), (-1, -1))
HIP_OFFSET_X_M = 0.1934
HIP_OFFSET_Y_M = 0.0465
THIGH_OFFSET_Y_M = 0.0955
THIGH_LENGTH_M = 0.213
CALF_LENGTH_M = 0.213
FOOT_RADIUS_M = 0.022
#: nominal standing joint angles (hip, thigh, calf), rad
NOMINAL_LEG_Q: tuple[float, float, float] = (0.0, 0.8, -1.5)
GRAVITY_M_S2 = 9.81
_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def go2_urdf_path() -> str:
    """Absolute path of the project's Go2 URDF (``envs/assets/go2.urdf``)."""
    return str(Path(__file__).resolve().parents[1] / "assets" / "go2.urdf")


def nominal_q() -> np.ndarray:
    """The 12 nominal standing joint angles (rad), in :data:`JOINT_NAMES` order."""
    return np.tile(np.asarray(NOMINAL_LEG_Q, dtype=float), 4)


def hip_positions_base() -> np.ndarray:
    """(4, 3) hip (abduction) joint origins in the base frame, m."""
    return np.array([[sx * HIP_OFFSET_X_M, sy * HIP_OFFSET_Y_M, 0.0] for sx, sy in LEG_SIGNS])


def _check_q(q: np.ndarray) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (12,):
        raise ValueError(f"q must have shape (12,) in JOINT_NAMES order, got {q.shape}")
    return q


class Go2Kinematics:
    """Pinocchio model of the Go2 legs (fixed base).

    Parameters
    ----------
    urdf_path:
        URDF to load; the project's Go2 by default.
    """

    def __init__(self, urdf_path: str | None = None) -> None:
        path = urdf_path or go2_urdf_path()
        self.model = pin.buildModelFromUrdf(path)
        self.data = self.model.createData()
        names = tuple(self.model.names[1:])
        if names != JOINT_NAMES:
            raise ValueError(f"URDF joint order {names} differs from {JOINT_NAMES}")
        self._foot_frames = [self.model.getFrameId(n) for n in FOOT_LINK_NAMES]
        # references into data.oMf (pinocchio updates them in place): no per-call lookups
        self._foot_placements = [self.data.oMf[f] for f in self._foot_frames]
        self.total_mass: float = float(sum(inert.mass for inert in self.model.inertias))
        self.lower_limits = np.asarray(self.model.lowerPositionLimit, dtype=float).copy()
        self.upper_limits = np.asarray(self.model.upperPositionLimit, dtype=float).copy()
        self.effort_limits = np.asarray(self.model.effortLimit, dtype=float).copy()
        self._g_world = np.array([0.0, 0.0, -GRAVITY_M_S2])

    # --- kinematics -------------------------------------------------------------
    def foot_positions_base(self, q: np.ndarray) -> np.ndarray:
        """(4, 3) foot link origins (sphere centres) in the base frame, m."""
        q = _check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return np.array([self.data.oMf[f].translation for f in self._foot_frames])

    def foot_jacobians_base(self, q: np.ndarray) -> np.ndarray:
        """(4, 3, 3): d(foot position in base) / d(that leg's hip, thigh, calf), m/rad."""
        q = _check_q(q)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        out = np.empty((4, 3, 3))
        for i, f in enumerate(self._foot_frames):
            J = pin.getFrameJacobian(self.model, self.data, f, _LWA)
            out[i] = J[:3, 3 * i : 3 * i + 3]
        return out

    def feet_and_jacobians_base(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Both :meth:`foot_positions_base` and :meth:`foot_jacobians_base` in one pass.

        One joint-Jacobian pass for all four legs; ``getFrameJacobian`` places each foot
        frame itself (``oMf = oMi * placement``, what ``updateFramePlacements`` computes),
        so the positions are read from the cached placements afterwards.
        """
        return self._feet_and_jacobians(_check_q(q))

    def _feet_and_jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`feet_and_jacobians_base` for a float64 (12,) ``q`` (the robot's read), unchecked."""
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        jac = np.empty((4, 3, 3))
        for i, f in enumerate(self._foot_frames):
            jac[i] = pin.getFrameJacobian(model, data, f, _LWA)[:3, 3 * i : 3 * i + 3]
        pos = np.array([m.translation for m in self._foot_placements])
        return pos, jac

    def foot_rotations_base(self, q: np.ndarray) -> np.ndarray:
        """(4, 3, 3) orientation of each foot link in the base frame (foot-to-base)."""
        q = _check_q(q)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return np.array([self.data.oMf[f].rotation for f in self._foot_frames])

    def leg_ik(self, leg: int | str, p_base: np.ndarray) -> np.ndarray:
        """Joint angles (hip, thigh, calf), rad, putting ``leg``'s foot at ``p_base`` (m, base).

        Knee-backward solution (calf < 0). Targets out of reach are pulled onto the
        reachable shell; the result is clipped to the joint limits.
        """
        i = LEG_NAMES.index(leg) if isinstance(leg, str) else int(leg)
        if not 0 <= i < 4:
            raise ValueError(f"leg must be 0..3 or one of {LEG_NAMES}, got {leg!r}")
        p = np.asarray(p_base, dtype=float)
        if p.shape != (3,):
            raise ValueError(f"p_base must have shape (3,), got {p.shape}")
        sx, sy = LEG_SIGNS[i]
        x = p[0] - sx * HIP_OFFSET_X_M
        y = p[1] - sy * HIP_OFFSET_Y_M
        z = p[2]
        d = sy * THIGH_OFFSET_Y_M
        r_yz2 = max(y * y + z * z - d * d, 1e-8)
        pz_h = -np.sqrt(r_yz2)
        q_hip = np.arctan2(z, y) - np.arctan2(pz_h, d)
        q_hip = wrap_angle(q_hip)
        L1, L2 = THIGH_LENGTH_M, CALF_LENGTH_M
        r2 = x * x + pz_h * pz_h
        c3 = np.clip((r2 - L1 * L1 - L2 * L2) / (2 * L1 * L2), -1.0, 1.0)
        q_calf = -np.arccos(c3)
        a = L1 + L2 * np.cos(q_calf)
        b = L2 * np.sin(q_calf)
        q_thigh = np.arctan2(-x, -pz_h) - np.arctan2(b, a)
        q = np.array([q_hip, q_thigh, q_calf])
        return np.clip(q, self.lower_limits[3 * i : 3 * i + 3], self.upper_limits[3 * i : 3 * i + 3])

    # --- statics ----------------------------------------------------------------
    def gravity_torques(self, q: np.ndarray, base_quat: np.ndarray) -> np.ndarray:
        """(12,) joint torques (N m) holding the legs against gravity, base at ``base_quat``.

        ``base_quat`` is the base orientation in the world, xyzw. Legs are taken as
        hanging free (no contact), the base as not accelerating.
        """
        q = _check_q(q)
        quat = np.asarray(base_quat, dtype=float)
        if quat.shape != (4,):
            raise ValueError(f"base_quat must be xyzw with shape (4,), got {quat.shape}")
        return self._gravity_torques(q, quat)

    def _gravity_torques(self, q: np.ndarray, quat: np.ndarray) -> np.ndarray:
        """:meth:`gravity_torques` for float64 ``q`` (12,) and ``quat`` (4,) (a robot state's), unchecked."""
        x, y, z, w = quat.tolist()
        R = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix()
        self.model.gravity.linear = R.T @ self._g_world
        return np.asarray(pin.computeGeneralizedGravity(self.model, self.data, q), dtype=float).copy()
