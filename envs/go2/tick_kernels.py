"""Compiled kernels (numba) of the trot controller's control tick and joint law.

The control law is :class:`envs.go2.locomotion.TrotController`'s, written once more as
loops over the four legs for :class:`envs.go2.compiled_controller.CompiledTrotController`
(the state it reads comes from :mod:`envs.go2.leg_kernels`):

* :func:`contact_flags`: command ramps and the touchdown estimate from the commanded torques
  (J^T f = g - tau per leg);
* :func:`tick_targets`: ground estimates, liftoff points and the integrated position and
  yaw targets;
* :func:`stance_qp_terms`: the stance QP's desired wrench and normal equations
  (:mod:`envs.go2.stance_qp`'s G and a; quadprog solves them);
* :func:`leg_torques`: tau_ff = -J^T R^T f on stance legs, the swing references (Raibert
  landing points, :func:`envs.go2.swing.swing_point`'s curve) and the swing PD held as a
  joint impedance;
* :func:`joint_law`: tau = tau_ff + Kq (q_des - q) - Dq dq.

The arithmetic is the reference's in another order (loops instead of BLAS calls), so results
agree to rounding (about 1e-12 relative, ``tests/envs/test_compiled_controller.py``), not bit
for bit. Every jitted function the kernels call is in this file, the swing curve and the
Raibert rule included (written again, not imported from :mod:`envs.go2.swing`): numba's cache
checks only the source file of the function it loads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# indices into the parameter vector P of leg_torques and friends (see CompiledTrotController)
P_SWING_S, P_STANCE_S, P_RAIBERT, P_MAX_OFFSET = 0, 1, 2, 3
P_LATE_DESCENT, P_LATE_DEPTH, P_SWING_HEIGHT, P_SWING_KP, P_SWING_KD, P_FOOT_R = 4, 5, 6, 7, 8, 9
N_PARAMS = 10


@njit(cache=True)
def _cross(a, b):
    """a x b of two 3-sequences, as a tuple (no allocation)."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True)
def _mv(M, v):
    """M v of a 3 x 3 array and a 3-sequence, as a tuple (numba's ``@`` would call BLAS)."""
    return (
        M[0, 0] * v[0] + M[0, 1] * v[1] + M[0, 2] * v[2],
        M[1, 0] * v[0] + M[1, 1] * v[1] + M[1, 2] * v[2],
        M[2, 0] * v[0] + M[2, 1] * v[1] + M[2, 2] * v[2],
    )


@njit(cache=True)
def _mtv(M, v):
    """M^T v of a 3 x 3 array and a 3-sequence, as a tuple."""
    return (
        M[0, 0] * v[0] + M[1, 0] * v[1] + M[2, 0] * v[2],
        M[0, 1] * v[0] + M[1, 1] * v[1] + M[2, 1] * v[2],
        M[0, 2] * v[0] + M[1, 2] * v[1] + M[2, 2] * v[2],
    )


@njit(cache=True)
def _mm(A, B, out):
    """out = A B (3 x 3 arrays)."""
    for r in range(3):
        for c in range(3):
            out[r, c] = A[r, 0] * B[0, c] + A[r, 1] * B[1, c] + A[r, 2] * B[2, c]


@njit(cache=True)
def _solve3(A, b):
    """x with A x = b (3 x 3, Gaussian elimination with partial pivoting); ok False if singular."""
    M = A.copy()
    x = b.copy()
    for c in range(3):
        p = c
        for r in range(c + 1, 3):
            if abs(M[r, c]) > abs(M[p, c]):
                p = r
        if M[p, c] == 0.0:
            return x, False
        if p != c:
            for k in range(3):
                M[c, k], M[p, k] = M[p, k], M[c, k]
            x[c], x[p] = x[p], x[c]
        for r in range(c + 1, 3):
            f = M[r, c] / M[c, c]
            for k in range(c, 3):
                M[r, k] -= f * M[c, k]
            x[r] -= f * x[c]
    for c in range(2, -1, -1):
        s = x[c]
        for k in range(c + 1, 3):
            s -= M[c, k] * x[k]
        x[c] = s / M[c, c]
    return x, True


@njit(cache=True)
def contact_flags(
    cmd, ramped, acc_step, g_tau, tau, jac, R, feet_w, ground_z, contact_force_n, foot_radius_m, contact_band_m
):
    """Ramp ``ramped`` towards ``cmd`` (in place) and estimate touchdowns.

    Returns (walking, contact (4,) bool): the legs whose upward foot force, from J^T f = g - tau
    (base frame, then world z), exceeds ``contact_force_n`` while the foot is within
    ``contact_band_m`` above its ground estimate. A singular leg Jacobian gives no contact
    on any leg (the reference's ``LinAlgError`` case).
    """
    for a in range(3):
        ramped[a] += min(max(cmd[a] - ramped[a], -acc_step[a]), acc_step[a])
    walking = (
        max(abs(cmd[0]), abs(cmd[1]), abs(cmd[2])) > 1e-3 or max(abs(ramped[0]), abs(ramped[1]), abs(ramped[2])) > 1e-3
    )
    contact = np.zeros(4, dtype=np.bool_)
    fz = np.zeros(4)
    for i in range(4):
        rhs = np.array(
            [g_tau[3 * i] - tau[3 * i], g_tau[3 * i + 1] - tau[3 * i + 1], g_tau[3 * i + 2] - tau[3 * i + 2]]
        )
        f_b, ok = _solve3(jac[i].T.copy(), rhs)
        if not ok:
            return walking, np.zeros(4, dtype=np.bool_)
        fz[i] = R[2, 0] * f_b[0] + R[2, 1] * f_b[1] + R[2, 2] * f_b[2]
    for i in range(4):
        contact[i] = fz[i] > contact_force_n and feet_w[i, 2] - foot_radius_m - ground_z[i] < contact_band_m
    return walking, contact


@njit(cache=True)
def tick_targets(td, lo, feet_w, ground_z, liftoff_pos, R, base_pos, ramped, dt, p_des, yaw_des, limits, foot_radius_m):
    """Ground estimates at touchdowns and liftoff points (in place), then the integrated
    position target (``p_des`` (2,), in place) and yaw target (from ``yaw_des``, rad).

    limits: (max_ground_step_m, max_pos_err_m, max_yaw_err_rad). Returns (yaw, e_yaw, cos yaw,
    sin yaw, vdx, vdy, ex, ey, new yaw_des): the base yaw, the clamped yaw error, the command's
    world velocity, the clamped position error (m) and the next yaw target.
    """
    max_step, max_pos, max_yaw = limits[0], limits[1], limits[2]
    for i in range(4):
        if td[i]:
            z = feet_w[i, 2] - foot_radius_m
            g = ground_z[i]
            ground_z[i] = min(max(z, g - max_step), g + max_step)
        if lo[i]:
            liftoff_pos[i] = feet_w[i]
    vx, vy, wz = ramped[0], ramped[1], ramped[2]
    yaw = math.atan2(R[1, 0], R[0, 0])
    cy, sy = math.cos(yaw), math.sin(yaw)
    vdx, vdy = cy * vx - sy * vy, sy * vx + cy * vy
    px = p_des[0] + vdx * dt
    py = p_des[1] + vdy * dt
    ex, ey = px - base_pos[0], py - base_pos[1]
    n = math.hypot(ex, ey)
    if n > max_pos:
        k = max_pos / n
        ex, ey = ex * k, ey * k
        px, py = base_pos[0] + ex, base_pos[1] + ey
    p_des[0], p_des[1] = px, py
    y = yaw_des + wz * dt
    e_yaw = (y - yaw + math.pi) % (2.0 * math.pi) - math.pi
    e_yaw = min(max(e_yaw, -max_yaw), max_yaw)
    return np.array([yaw, e_yaw, cy, sy, vdx, vdy, ex, ey, yaw + e_yaw])


@njit(cache=True)
def stance_qp_terms(
    stance, feet_w, base_pos, R, com_b, inertia_b, base_vel, base_w, z_des, aux, wz, gains, mass, weights, reg, gravity
):
    """The stance QP's desired wrench (6,) and its normal equations G (3n, 3n), a (3n,).

    Rows: sum f = m (a* + g), sum r x f = R I R^T alpha*, r from the centre of mass to each
    stance foot; G = A^T S A + eps I, a = A^T S w (:func:`envs.go2.stance_qp.solve_stance_forces`).
    aux: :func:`tick_targets`'s output; gains: (kp_xy, kd_xy, kp_z, kd_z, kp_att (3), kd_att (3)).
    """
    yaw, e_yaw, ex, ey, vdx, vdy = aux[0], aux[1], aux[6], aux[7], aux[4], aux[5]
    d = _mv(R, com_b)
    com_w = (base_pos[0] + d[0], base_pos[1] + d[1], base_pos[2] + d[2])
    cd, sd = math.cos(yaw + e_yaw), math.sin(yaw + e_yaw)
    R_des = np.array([[cd, -sd, 0.0], [sd, cd, 0.0], [0.0, 0.0, 1.0]])
    E = np.empty((3, 3))
    _mm(R_des, R.T, E)
    rot_err = (0.5 * (E[2, 1] - E[1, 2]), 0.5 * (E[0, 2] - E[2, 0]), 0.5 * (E[1, 0] - E[0, 1]))
    w_des = (0.0, 0.0, wz)
    alpha = np.empty(3)
    for a in range(3):
        alpha[a] = gains[4 + a] * rot_err[a] + gains[7 + a] * (w_des[a] - base_w[a])
    wrench = np.empty(6)
    wrench[0] = mass * (gains[0] * ex + gains[1] * (vdx - base_vel[0]))
    wrench[1] = mass * (gains[0] * ey + gains[1] * (vdy - base_vel[1]))
    wrench[2] = mass * (gains[2] * (z_des - base_pos[2]) - gains[3] * base_vel[2] + gravity)
    moment = _mv(R, _mv(inertia_b, _mtv(R, alpha)))
    wrench[3], wrench[4], wrench[5] = moment
    n = 0
    for i in range(4):
        if stance[i]:
            n += 1
    A = np.zeros((6, 3 * n))
    k = 0
    for i in range(4):
        if not stance[i]:
            continue
        rx, ry, rz = feet_w[i, 0] - com_w[0], feet_w[i, 1] - com_w[1], feet_w[i, 2] - com_w[2]
        x, y, z = 3 * k, 3 * k + 1, 3 * k + 2
        A[0, x] = A[1, y] = A[2, z] = 1.0
        A[3, y], A[3, z] = -rz, ry
        A[4, x], A[4, z] = rz, -rx
        A[5, x], A[5, y] = -ry, rx
        k += 1
    G = np.zeros((3 * n, 3 * n))
    a_vec = np.zeros(3 * n)
    for r in range(3 * n):
        for c in range(3 * n):
            s = 0.0
            for j in range(6):
                s += A[j, r] * weights[j] * A[j, c]
            G[r, c] = s
        G[r, r] += reg
        s = 0.0
        for j in range(6):
            s += A[j, r] * weights[j] * wrench[j]
        a_vec[r] = s
    return wrench, G, a_vec


@njit(cache=True)
def _raibert(hip, v_hip, v_des, t_td, stance_s, gain_s, max_off):
    """:func:`envs.go2.swing.raibert_landing_xy`."""
    t = max(t_td, 0.0)
    xy = [0.0, 0.0]
    for a in range(2):
        v = v_hip[a]
        off = v * stance_s * 0.5 + gain_s * (v - v_des[a])
        off = min(max(off, -max_off), max_off)
        xy[a] = hip[a] + v * t + off
    return xy[0], xy[1]


@njit(cache=True)
def _swing_point(u, start, end, height_m, duration_s):
    """:func:`envs.go2.swing.swing_point`."""
    u = min(max(u, 0.0), 1.0)
    w = u * (1.0 - u)
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * w * w / duration_s
    apex = max(start[2], end[2]) + height_m - 0.5 * (start[2] + end[2])
    bump = 64.0 * w * w * w
    dbump = 192.0 * w * w * (1.0 - 2.0 * u) / duration_s
    pos = (
        start[0] + (end[0] - start[0]) * s,
        start[1] + (end[1] - start[1]) * s,
        start[2] + (end[2] - start[2]) * s + apex * bump,
    )
    vel = ((end[0] - start[0]) * ds, (end[1] - start[1]) * ds, (end[2] - start[2]) * ds + apex * dbump)
    return pos, vel


@njit(cache=True)
def leg_torques(
    forces,
    R,
    jac,
    g_tau,
    stance,
    late,
    progress,
    late_since,
    t_s,
    landing,
    liftoff_pos,
    ground_z,
    hips_xy,
    base_pos,
    base_vel,
    base_w,
    feet_w,
    aux,
    wz,
    P,
    tau_ff,
    Kq,
    Dq,
):
    """The joint law's terms for the next control period (``tau_ff`` (4, 3), ``Kq``, ``Dq`` (4, 3, 3), in place).

    Stance legs: tau_ff = -J^T R^T f. Swing legs: landing points by the Raibert rule until
    85 % of the swing (``landing``, in place), then frozen; a late leg (late since
    ``late_since``, s, now ``t_s``) reaches down below its landing point; references on the swing curve; Cartesian PD
    through J^T plus gravity, held as Kq = kp J^T J, Dq = kd J^T J. P: the parameters at
    the ``P_*`` indices.
    """
    cy, sy, vdx, vdy = aux[2], aux[3], aux[4], aux[5]
    kp, kd = P[P_SWING_KP], P[P_SWING_KD]
    for i in range(4):
        J = jac[i]
        if stance[i]:
            f_b = _mtv(R, forces[i])
            for r in range(3):
                tau_ff[i, r] = -(J[0, r] * f_b[0] + J[1, r] * f_b[1] + J[2, r] * f_b[2])
            Kq[i] = 0.0
            Dq[i] = 0.0
            continue
        land = landing[i]
        if late[i]:
            depth = min(P[P_LATE_DESCENT] * (t_s - late_since[i]), P[P_LATE_DEPTH])
            p_ref = (land[0], land[1], land[2] - depth)
            v_ref = (0.0, 0.0, -P[P_LATE_DESCENT])
        else:
            u = progress[i]
            if u < 0.85:
                hx, hy = hips_xy[i, 0], hips_xy[i, 1]
                rx = R[0, 0] * hx + R[0, 1] * hy
                ry = R[1, 0] * hx + R[1, 1] * hy
                rz = R[2, 0] * hx + R[2, 1] * hy
                v_hip = (base_vel[0] + base_w[1] * rz - base_w[2] * ry, base_vel[1] + base_w[2] * rx - base_w[0] * rz)
                v_des = (vdx - wz * ry, vdy + wz * rx)
                hip = (base_pos[0] + cy * hx - sy * hy, base_pos[1] + sy * hx + cy * hy)
                xy = _raibert(hip, v_hip, v_des, (1.0 - u) * P[P_SWING_S], P[P_STANCE_S], P[P_RAIBERT], P[P_MAX_OFFSET])
                land[0], land[1] = xy[0], xy[1]
                land[2] = ground_z[i] + P[P_FOOT_R] - 0.01
            p_ref, v_ref = _swing_point(u, liftoff_pos[i], land, P[P_SWING_HEIGHT], P[P_SWING_S])
        foot = feet_w[i]
        wr = _cross(base_w, (foot[0] - base_pos[0], foot[1] - base_pos[1], foot[2] - base_pos[2]))
        F_w = (
            kp * (p_ref[0] - foot[0]) + kd * (v_ref[0] - base_vel[0] - wr[0]),
            kp * (p_ref[1] - foot[1]) + kd * (v_ref[1] - base_vel[1] - wr[1]),
            kp * (p_ref[2] - foot[2]) + kd * (v_ref[2] - base_vel[2] - wr[2]),
        )
        F_b = _mtv(R, F_w)
        for r in range(3):
            tau_ff[i, r] = J[0, r] * F_b[0] + J[1, r] * F_b[1] + J[2, r] * F_b[2] + g_tau[3 * i + r]
            for c in range(3):
                jtj = J[0, r] * J[0, c] + J[1, r] * J[1, c] + J[2, r] * J[2, c]
                Kq[i, r, c] = kp * jtj
                Dq[i, r, c] = kd * jtj


@njit(cache=True)
def joint_law(tau_ff, Kq, Dq, q_des, q, dq):
    """(12,) tau = tau_ff + Kq (q_des - q) - Dq dq per leg (the robot clamps it to its effort limits)."""
    tau = np.empty(12)
    for i in range(4):
        for r in range(3):
            t = tau_ff[i, r]
            for c in range(3):
                j = 3 * i + c
                t += Kq[i, r, c] * (q_des[j] - q[j]) - Dq[i, r, c] * dq[j]
            tau[3 * i + r] = t
    return tau
