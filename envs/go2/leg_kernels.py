"""Compiled kernel (numba) of the state a control tick reads: base pose and velocity, and the
four legs' foot positions, Jacobians and gravity torques.

:func:`base_and_legs` is :meth:`envs.go2.robot.Go2Robot.read_state` plus
:meth:`envs.go2.kinematics.Go2Kinematics.gravity_torques` for
:class:`envs.go2.compiled_controller.CompiledTrotController`. The leg model is pinocchio's
(:func:`leg_model`: joint placements, link masses and centres of mass of
``envs/assets/go2.urdf``); the chain hip (about x), thigh and calf (about y) is evaluated in
closed form, where pinocchio walks the general tree, so results agree to rounding
(``tests/envs/test_compiled_controller.py``). Every jitted function this kernel calls is in
this file: numba's cache checks only the source file of the function it loads, so a helper
imported from another file could change without the cached kernel noticing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def leg_model(kin) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Arrays of a :class:`Go2Kinematics` model for :func:`base_and_legs`.

    Returns joint_xyz (4, 3, 3): the hip, thigh and calf joint placements (translations in
    the parent frame, m); levers (4, 3, 3): each link's centre of mass in its joint frame,
    m; masses (4, 3), kg; foot_xyz (4, 3): the foot frame in the calf frame, m. Checks that
    the tree is the Go2's: pure-translation placements, joints about x, y, y per leg.
    """
    m = kin.model
    joint_xyz = np.empty((4, 3, 3))
    levers = np.empty((4, 3, 3))
    masses = np.empty((4, 3))
    foot_xyz = np.empty((4, 3))
    kinds = ("JointModelRX", "JointModelRY", "JointModelRY")
    for i in range(4):
        for k in range(3):
            j = 1 + 3 * i + k
            placement = m.jointPlacements[j]
            if m.joints[j].shortname() != kinds[k] or not np.array_equal(placement.rotation, np.eye(3)):
                raise ValueError(f"joint {m.names[j]} is not the Go2 chain the compiled kinematics assume")
            joint_xyz[i, k] = placement.translation
            levers[i, k] = m.inertias[j].lever
            masses[i, k] = m.inertias[j].mass
        frame = m.frames[kin._foot_frames[i]]
        if frame.parentJoint != 3 * i + 3 or not np.array_equal(frame.placement.rotation, np.eye(3)):
            raise ValueError(f"foot frame {frame.name} is not on its calf as the compiled kinematics assume")
        foot_xyz[i] = frame.placement.translation
    return joint_xyz, levers, masses, foot_xyz


@njit(cache=True)
def _quat_mul(a, b):
    """Hamilton product of xyzw quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


@njit(cache=True)
def _quat_rot(q):
    """Rotation matrix of a unit xyzw quaternion."""
    x, y, z, w = q
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    R = np.empty((3, 3))
    R[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    R[0, 1] = 2.0 * (x * y - z * w)
    R[0, 2] = 2.0 * (x * z + y * w)
    R[1, 0] = 2.0 * (x * y + z * w)
    R[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    R[1, 2] = 2.0 * (y * z - x * w)
    R[2, 0] = 2.0 * (x * z - y * w)
    R[2, 1] = 2.0 * (y * z + x * w)
    R[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return R


@njit(cache=True)
def _rot_link(c0, s0, cb, sb, x, y, z):
    """R1(q0) Ry(b) (x, y, z): a leg link's rotation in the base frame (R1 about x, Ry about y)."""
    return cb * x + sb * z, s0 * sb * x + c0 * y - s0 * cb * z, -c0 * sb * x + s0 * y + c0 * cb * z


@njit(cache=True)
def base_and_legs(com, com_quat, v_com, w, inv_pos, inv_quat, q, joint_xyz, levers, masses, foot_xyz, gravity):
    """A control tick's state from PyBullet's base (inertial frame) and the joint angles.

    com, com_quat: the base's inertial frame in the world (m, xyzw); v_com, w: its linear
    (m/s) and angular (rad/s) velocity, world; inv_pos, inv_quat: the inverse of the link
    frame's inertial offset; q: (12,) joint angles; gravity: m/s^2 (positive, along -z).
    Returns base_pos (3,), base_quat (4,), R (3, 3), base_lin_vel (3,), feet_w (4, 3),
    feet_b (4, 3), jac (4, 3, 3) and g_tau (12,): the torques holding the legs against
    gravity with the base at R (Go2Kinematics.gravity_torques).
    """
    Rc = _quat_rot(com_quat)
    pos = np.empty(3)
    for a in range(3):
        pos[a] = com[a] + (Rc[a, 0] * inv_pos[0] + Rc[a, 1] * inv_pos[1] + Rc[a, 2] * inv_pos[2])
    quat = _quat_mul(com_quat, inv_quat)
    R = _quat_rot(quat)
    ox, oy, oz = com[0] - pos[0], com[1] - pos[1], com[2] - pos[2]
    vel = np.empty(3)
    vel[0] = v_com[0] - (w[1] * oz - w[2] * oy)
    vel[1] = v_com[1] - (w[2] * ox - w[0] * oz)
    vel[2] = v_com[2] - (w[0] * oy - w[1] * ox)
    gx, gy, gz = -gravity * R[2, 0], -gravity * R[2, 1], -gravity * R[2, 2]  # R^T (0, 0, -g)
    feet_b = np.empty((4, 3))
    feet_w = np.empty((4, 3))
    jac = np.empty((4, 3, 3))
    g_tau = np.empty(12)
    origins = np.empty((3, 3))  # hip, thigh and calf joint origins (base frame)
    coms = np.empty((3, 3))  # the three links' centres of mass
    axes = np.zeros((3, 3))
    axes[0, 0] = 1.0  # the hip turns about the base's x; thigh and calf about the hip frame's y
    for i in range(4):
        c0, s0 = math.cos(q[3 * i]), math.sin(q[3 * i])
        # each link's rotation R1 Ry(b) (b: 0 for the hip link, q1 for the thigh, q1 + q2 for the calf)
        cb = (1.0, math.cos(q[3 * i + 1]), math.cos(q[3 * i + 1] + q[3 * i + 2]))
        sb = (0.0, math.sin(q[3 * i + 1]), math.sin(q[3 * i + 1] + q[3 * i + 2]))
        for a in range(3):
            origins[0, a] = joint_xyz[i, 0, a]
        for k in range(3):
            if k > 0:  # joint k's origin: the parent's plus its placement, turned by the parent link
                x, y, z = _rot_link(
                    c0, s0, cb[k - 1], sb[k - 1], joint_xyz[i, k, 0], joint_xyz[i, k, 1], joint_xyz[i, k, 2]
                )
                origins[k, 0], origins[k, 1], origins[k, 2] = (
                    origins[k - 1, 0] + x,
                    origins[k - 1, 1] + y,
                    origins[k - 1, 2] + z,
                )
            x, y, z = _rot_link(c0, s0, cb[k], sb[k], levers[i, k, 0], levers[i, k, 1], levers[i, k, 2])
            coms[k, 0], coms[k, 1], coms[k, 2] = origins[k, 0] + x, origins[k, 1] + y, origins[k, 2] + z
        x, y, z = _rot_link(c0, s0, cb[2], sb[2], foot_xyz[i, 0], foot_xyz[i, 1], foot_xyz[i, 2])
        fx, fy, fz = origins[2, 0] + x, origins[2, 1] + y, origins[2, 2] + z
        axes[1, 1] = axes[2, 1] = c0
        axes[1, 2] = axes[2, 2] = s0
        for k in range(3):
            ax, ay, az = axes[k, 0], axes[k, 1], axes[k, 2]
            ox, oy, oz = origins[k, 0], origins[k, 1], origins[k, 2]
            dx, dy, dz = fx - ox, fy - oy, fz - oz
            jac[i, 0, k] = ay * dz - az * dy
            jac[i, 1, k] = az * dx - ax * dz
            jac[i, 2, k] = ax * dy - ay * dx
            t = 0.0
            for m in range(k, 3):  # links at and below joint k: m (a x (c_m - o_k)) . g
                dx, dy, dz = coms[m, 0] - ox, coms[m, 1] - oy, coms[m, 2] - oz
                t -= masses[i, m] * ((ay * dz - az * dy) * gx + (az * dx - ax * dz) * gy + (ax * dy - ay * dx) * gz)
            g_tau[3 * i + k] = t
        feet_b[i, 0], feet_b[i, 1], feet_b[i, 2] = fx, fy, fz
        for a in range(3):
            feet_w[i, a] = pos[a] + (R[a, 0] * fx + R[a, 1] * fy + R[a, 2] * fz)
    return pos, quat, R, vel, feet_w, feet_b, jac, g_tau
