"""The Go2 in PyBullet: load, reset to a stand, batched state reads, torque commands.

Frames: ``world`` is the PyBullet world (= odom in simulation). PyBullet reports the
base's centre-of-mass frame; :class:`RobotState` gives the URDF base link origin, which
is what :mod:`envs.go2.kinematics` and a real robot's state estimator use.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, fields
from operator import itemgetter
from typing import Callable

import numpy as np
import pybullet as p

from envs.go2.kinematics import (
    FOOT_LINK_NAMES,
    FOOT_RADIUS_M,
    JOINT_NAMES,
    Go2Kinematics,
    go2_urdf_path,
    nominal_q,
)

_TORQUE_CONTROL = p.TORQUE_CONTROL
#: base height below which (above the ground under it, m) the robot counts as fallen
FALL_HEIGHT_M = 0.15
#: |roll| or |pitch| above which (rad) the robot counts as fallen
FALL_TILT_RAD = 1.0


@dataclass(frozen=True)
class RobotState:
    """One proprioceptive snapshot.

    stamp_s: simulation time, s. q, dq, tau: (12,) joint angles (rad), velocities
    (rad/s) and torques (N m; the commanded torque, which is what the motor applied).
    base_pos: (3,) URDF base link origin in world, m; base_quat: (4,) xyzw;
    base_lin_vel: (3,) velocity of the base link origin in world, m/s; base_ang_vel:
    (3,) in world, rad/s. foot_pos: (4, 3) foot centres in world, m.
    foot_jacobians_base: (4, 3, 3) per-leg Jacobians in the base frame, m/rad.
    foot_pos_base: (4, 3) foot centres in the base frame, m. rot: (3, 3) base-to-world.
    """

    stamp_s: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    base_pos: np.ndarray
    base_quat: np.ndarray
    base_lin_vel: np.ndarray
    base_ang_vel: np.ndarray
    foot_pos: np.ndarray
    foot_jacobians_base: np.ndarray
    foot_pos_base: np.ndarray
    rot: np.ndarray

    @property
    def rpy(self) -> np.ndarray:
        """(roll, pitch, yaw), rad, of the base in world (ZYX convention)."""
        R = self.rot
        return np.array(
            [np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0])]
        )


_FIELDS = tuple(f.name for f in fields(RobotState))
_first, _second = itemgetter(0), itemgetter(1)


def _new_state(*values) -> RobotState:
    """``RobotState(*values)`` without the frozen dataclass's per-field ``object.__setattr__``
    (the same instance: a plain ``__dict__`` of the same fields; read once per control tick)."""
    state = object.__new__(RobotState)
    state.__dict__.update(zip(_FIELDS, values))
    return state


class Go2Robot:
    """A Go2 body in an existing PyBullet client, driven by joint torques.

    Parameters
    ----------
    client_id: PyBullet client. time_step_s: the client's physics step (s), used for the
    time stamp. ground_height: function (x, y) -> ground height (m, world) used by
    :meth:`reset` and :meth:`is_fallen`; flat z = 0 by default.
    kinematics: shared :class:`Go2Kinematics`; a new one when omitted.
    """

    def __init__(
        self,
        client_id: int,
        time_step_s: float = 0.002,
        ground_height: Callable[[float, float], float] | None = None,
        kinematics: Go2Kinematics | None = None,
    ) -> None:
        if time_step_s <= 0:
            raise ValueError(f"time_step_s must be > 0, got {time_step_s}")
        self.client_id = client_id
        self.time_step_s = float(time_step_s)
        self.kin = kinematics or Go2Kinematics()
        self.ground_height = ground_height or (lambda x, y: 0.0)
        self.body_id = p.loadURDF(
            go2_urdf_path(),
            [0, 0, 0.4],
            useFixedBase=False,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=client_id,
        )
        name_to_index: dict[str, int] = {}
        link_to_index: dict[str, int] = {}
        for j in range(p.getNumJoints(self.body_id, physicsClientId=client_id)):
            info = p.getJointInfo(self.body_id, j, physicsClientId=client_id)
            name_to_index[info[1].decode()] = j
            link_to_index[info[12].decode()] = j
        self.joint_ids = [name_to_index[n] for n in JOINT_NAMES]
        self.foot_link_ids = [link_to_index[n] for n in FOOT_LINK_NAMES]
        self._foot_link_to_leg = {lid: i for i, lid in enumerate(self.foot_link_ids)}
        self.effort_limits = np.array(
            [p.getJointInfo(self.body_id, j, physicsClientId=client_id)[10] for j in self.joint_ids]
        )
        self._neg_effort = -self.effort_limits
        dyn = p.getDynamicsInfo(self.body_id, -1, physicsClientId=client_id)
        # PyBullet's base frame is the inertial frame: offset and rotated (principal axes)
        self.com_local = np.asarray(dyn[3])
        self._inertial_quat = tuple(dyn[4])
        self._inv_inertial = p.invertTransform(dyn[3], dyn[4])
        self.total_mass = float(
            sum(
                p.getDynamicsInfo(self.body_id, j, physicsClientId=client_id)[0]
                for j in range(-1, p.getNumJoints(self.body_id, physicsClientId=client_id))
            )
        )
        # default velocity motors off: the joints are driven by torques only
        p.setJointMotorControlArray(
            self.body_id, self.joint_ids, p.VELOCITY_CONTROL, forces=[0.0] * 12, physicsClientId=client_id
        )
        self._tau = np.zeros(12)
        self._steps = 0
        #: wall time spent inside ``stepSimulation`` since construction (s), for the benchmarks' shares
        self.physics_s = 0.0
        self._contacts: tuple | None = None  # getContactPoints of the current physics state
        self.stand_height_m = float(-self.kin.foot_positions_base(nominal_q())[:, 2].mean() + FOOT_RADIUS_M)

    # --- reset -----------------------------------------------------------------
    def reset(
        self,
        x: float,
        y: float,
        yaw: float,
        z: float | None = None,
        q: np.ndarray | None = None,
        keep_clock: bool = False,
    ) -> RobotState:
        """Place the base link origin at (x, y, z) with ``yaw`` (rad), legs at ``q``, at rest.

        ``z`` defaults to the nominal stand height above the ground at (x, y); ``q``
        defaults to the nominal stand. The clock (``stamp_s``) restarts at 0 unless
        ``keep_clock`` (a recovery in place: time goes on).
        """
        q = nominal_q() if q is None else np.asarray(q, dtype=float)
        if q.shape != (12,):
            raise ValueError(f"q must have shape (12,), got {q.shape}")
        if z is None:
            z = float(self.ground_height(x, y)) + self.stand_height_m + 0.005
        quat = p.getQuaternionFromEuler([0.0, 0.0, yaw])
        R = np.asarray(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        com = np.array([x, y, z]) + R @ self.com_local
        cid = self.client_id
        _, com_quat = p.multiplyTransforms([0, 0, 0], quat, [0, 0, 0], self._inertial_quat)
        p.resetBasePositionAndOrientation(self.body_id, com.tolist(), com_quat, physicsClientId=cid)
        p.resetBaseVelocity(self.body_id, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for j, qj in zip(self.joint_ids, q):
            p.resetJointState(self.body_id, j, float(qj), 0.0, physicsClientId=cid)
        p.setJointMotorControlArray(
            self.body_id, self.joint_ids, p.VELOCITY_CONTROL, forces=[0.0] * 12, physicsClientId=cid
        )
        self._tau = np.zeros(12)
        self._contacts = None
        if not keep_clock:
            self._steps = 0
        return self.read_state()

    # --- reads -------------------------------------------------------------------
    def read_raw(self) -> tuple[np.ndarray, np.ndarray, tuple, tuple, tuple, tuple]:
        """(q, dq, com, com_quat, v_com, w): the joints (float64 (12,) arrays) and PyBullet's base
        inertial frame (position, xyzw, linear and angular velocity, world; tuples), batched reads."""
        cid, body = self.client_id, self.body_id
        js = p.getJointStates(body, self.joint_ids, physicsClientId=cid)
        q = np.fromiter(map(_first, js), float, 12)
        dq = np.fromiter(map(_second, js), float, 12)
        com, com_quat = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        v_com, w = p.getBaseVelocity(body, physicsClientId=cid)
        return q, dq, com, com_quat, v_com, w

    def read_state(self) -> RobotState:
        """Read joints and base in batched calls; derive feet and Jacobians."""
        q, dq, com, com_quat, v_com, w = self.read_raw()
        pos, quat = p.multiplyTransforms(com, com_quat, self._inv_inertial[0], self._inv_inertial[1])
        R = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
        # velocity of the link origin: v_com - w x (com - origin), in plain floats (same arithmetic)
        wx, wy, wz = w
        ox, oy, oz = com[0] - pos[0], com[1] - pos[1], com[2] - pos[2]
        base_vel = np.array(
            [v_com[0] - (wy * oz - wz * oy), v_com[1] - (wz * ox - wx * oz), v_com[2] - (wx * oy - wy * ox)]
        )
        base_pos = np.array(pos)
        feet_b, jac = self.kin._feet_and_jacobians(q)  # q: float64 (12,), as checked there
        feet_w = base_pos + feet_b @ R.T
        return _new_state(
            self._steps * self.time_step_s,
            q,
            dq,
            self._tau,  # apply_torques stores a new array each step, never written in place
            base_pos,
            np.array(quat),
            base_vel,
            np.array(w),
            feet_w,
            jac,
            feet_b,
            R,
        )

    def read_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq): the 12 joint angles (rad) and velocities (rad/s), one batched call."""
        js = p.getJointStates(self.body_id, self.joint_ids, physicsClientId=self.client_id)
        return np.fromiter(map(_first, js), float, 12), np.fromiter(map(_second, js), float, 12)

    # --- commands ------------------------------------------------------------------
    def apply_torques(self, tau: np.ndarray) -> np.ndarray:
        """Command joint torques (N m) for the next physics step, clamped to the effort limits.

        Returns the clamped torques, which are recorded as the measured torques. Must be
        called before every ``stepSimulation`` (TORQUE_CONTROL lasts one step).
        """
        tau = np.asarray(tau, dtype=float)
        if tau.shape != (12,):
            raise ValueError(f"tau must have shape (12,), got {tau.shape}")
        return self._command_torques(tau)

    def _command_torques(self, tau: np.ndarray) -> np.ndarray:
        """:meth:`apply_torques` for a float64 (12,) array (the controller's), without the checks."""
        tau = np.minimum(np.maximum(tau, self._neg_effort), self.effort_limits)
        p.setJointMotorControlArray(
            self.body_id, self.joint_ids, _TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=self.client_id
        )
        self._tau = tau
        return tau

    def step_simulation(self) -> None:
        """Advance physics one step and the robot's clock (its wall time adds to :attr:`physics_s`)."""
        t0 = time.perf_counter()
        p.stepSimulation(physicsClientId=self.client_id)
        self.physics_s += time.perf_counter() - t0
        self._steps += 1
        self._contacts = None

    @property
    def time_s(self) -> float:
        """Simulation time since the last reset, s."""
        return self._steps * self.time_step_s

    def contact_points(self) -> tuple:
        """``getContactPoints(bodyA=robot)`` of the current physics state, queried once per state.

        The foot-force sensor and the ground-truth log read the same state each tick; the
        query runs once and is kept until the next :meth:`step_simulation` or :meth:`reset`.
        (A state changed behind the robot's back, e.g. ``restoreState`` without a reset,
        must be followed by :meth:`reset`, as every caller here does.)
        """
        if self._contacts is None:
            self._contacts = p.getContactPoints(bodyA=self.body_id, physicsClientId=self.client_id)
        return self._contacts

    # --- validation ------------------------------------------------------------------
    def contact_forces_ground_truth(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Ground truth from the simulator, for validation only (controllers must not use it).

        Returns (forces (4, 3): world force exerted on each foot by what it touches, N;
        in_contact (4,) bool; body_ids (4,) int: the body each foot touches, -1 if none).
        A foot is in contact when a contact point touches (distance <= 0) or carries normal
        force: Bullet also reports speculative points up to a millimetre above a triangle
        mesh, with no force, which would start stances early and end them late.
        """
        forces = [[0.0, 0.0, 0.0] for _ in range(4)]
        flags = [False] * 4
        bodies = [-1] * 4
        for c in self.contact_points():
            leg = self._foot_link_to_leg.get(c[3])
            if leg is None or c[2] == self.body_id:
                continue
            # normal, lateral and spinning friction parts, per component in numpy's order
            fn, n, f1, d1, f2, d2 = c[9], c[7], c[10], c[11], c[12], c[13]
            acc = forces[leg]
            for a in range(3):
                acc[a] += (fn * n[a] + f1 * d1[a]) + f2 * d2[a]
            if c[8] <= 0.0 or c[9] > 0.0:
                flags[leg] = True
                bodies[leg] = c[2]
        return np.array(forces), np.array(flags), np.array(bodies, dtype=int)

    def is_fallen(self, state: RobotState | None = None) -> bool:
        """True when the base is below 0.15 m above the ground or |roll|/|pitch| > 1 rad."""
        s = state or self.read_state()
        R = s.rot
        roll = np.arctan2(R[2, 1], R[2, 2])
        pitch = -np.arcsin(min(max(R[2, 0], -1.0), 1.0))
        h = s.base_pos[2] - float(self.ground_height(s.base_pos[0], s.base_pos[1]))
        upright = h >= FALL_HEIGHT_M and abs(roll) <= FALL_TILT_RAD and abs(pitch) <= FALL_TILT_RAD
        return not bool(upright)  # a non-finite state is fallen, not upright
