"""Velocity-tracking trot for the Go2: phase-clock gait, QP stance forces, PD swing.

Commands (vx, vy, wz) are in the base's yaw-aligned frame, m/s and rad/s, and reach the
controller through acceleration-limited ramps. Rates (defaults, 2 ms physics):

* every physics step (500 Hz), the joint law tau = tau_ff + Kq (q_des - q) - Dq dq per
  leg (3 x 3 gains), clamped to the effort limits by :class:`Go2Robot`;
* every ``control_every`` steps (250 Hz), a control tick: state read, gait clock with
  early/late touchdown (:mod:`envs.go2.gait`, touchdown estimated from the commanded torques,
  never from the simulator's contacts), Raibert landing points and swing curves
  (:mod:`envs.go2.swing`); swing legs get a Cartesian PD through J^T plus gravity
  compensation, held until the next tick as the joint impedance Kq = J^T Kp J;
* every ``qp_every`` ticks (125 Hz) and whenever the stance set changes, the stance
  force QP (:mod:`envs.go2.stance_qp`) on height, attitude, velocity and integrated
  position/yaw; stance legs get tau_ff = -J^T R^T f.

Base state is read from the simulator (no estimator). The QP assumes a fixed friction
(0.4): on less friction the feet really slip.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from common.angles import wrap_angle
from common.fastnp import solve
from envs.go2.controller_config import CONTROLLER_BACKENDS, ControllerConfig  # noqa: F401  (re-exported)
from envs.go2.gait import LATE, STANCE, GaitClock, GaitConfig
from envs.go2.kinematics import (
    FOOT_RADIUS_M,
    HIP_OFFSET_X_M,
    LEG_SIGNS,
    go2_urdf_path,
    nominal_q,
)
from envs.go2.robot import Go2Robot, RobotState
from envs.go2.stance_qp import solve_stance_forces
from envs.go2.swing import raibert_landing_xy, swing_point

G = 9.81


def _rot_error(R_des: np.ndarray, R: np.ndarray) -> np.ndarray:
    """World-frame rotation vector (small-angle) taking R to R_des."""
    E = R_des @ R.T
    return 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])


def _centroidal_inertia() -> tuple[np.ndarray, np.ndarray]:
    """COM (base frame, m) and inertia about it (base axes, kg m^2) at the nominal stand."""
    model = pin.buildModelFromUrdf(go2_urdf_path(), pin.JointModelFreeFlyer())
    data = model.createData()
    q = np.concatenate([np.zeros(6), [1.0], nominal_q()])
    pin.ccrba(model, data, q, np.zeros(model.nv))
    com = np.asarray(pin.centerOfMass(model, data, q)).copy()
    return com, np.asarray(data.Ig.inertia).copy()


class TrotController:
    """Trot controller driving a :class:`Go2Robot`; one :meth:`step` = one physics step.

    Public state: ``command`` (set) and ``ramped`` (tracked) velocity commands; ``state``,
    the :class:`RobotState` of the last control tick; ``gait``, the :class:`GaitClock`
    (``mode`` per leg, ``touchdown_event`` / ``liftoff_event`` of the last tick);
    ``forces``, the last stance QP forces (world, N, on the feet); ``landing``, the swing
    landing points (world, m). A zero command parks the gait in a four-foot stand.
    """

    def __init__(
        self, robot: Go2Robot, gait: GaitConfig = GaitConfig(), config: ControllerConfig = ControllerConfig()
    ) -> None:
        self.robot = robot
        self.kin = robot.kin
        self.config = config
        self.gait = GaitClock(gait)
        self.dt = robot.time_step_s
        self.mass = robot.total_mass
        self.com_b, self.inertia_b = _centroidal_inertia()
        self._acc_step = np.asarray(config.max_acc) * (self.dt * config.control_every)
        self._acc_step_list = self._acc_step.tolist()
        self._kp_att = np.asarray(config.kp_att, dtype=float).tolist()
        self._kd_att = np.asarray(config.kd_att, dtype=float).tolist()
        self._control_every = config.control_every
        self.hips_b = np.array([[sx * HIP_OFFSET_X_M, sy * config.foot_y_m, 0.0] for sx, sy in LEG_SIGNS])
        self._hips_xy = [(float(h[0]), float(h[1])) for h in self.hips_b]
        self.reset()

    # --- commands -------------------------------------------------------------------
    def set_command(self, vx: float, vy: float, wz: float) -> None:
        """Target base velocity: vx, vy (m/s, yaw-aligned base frame), wz (rad/s); clipped."""
        if not all(math.isfinite(v) for v in (vx, vy, wz)):
            raise ValueError(f"command must be finite, got {(vx, vy, wz)}")
        lim = self.config.max_cmd
        # np.clip's min(max(v, -l), l) on plain floats (finite inputs: the same values)
        self.command = np.array([min(max(float(v), -lim[a]), lim[a]) for a, v in enumerate((vx, vy, wz))], dtype=float)

    def reset(self) -> None:
        """Forget targets and gait state; call after :meth:`Go2Robot.reset`."""
        self.gait.reset()
        self.command = np.zeros(3)
        self.ramped = np.zeros(3)
        s = self.robot.read_state()
        self.state = s
        self.p_des = s.base_pos[:2].copy()
        self.yaw_des = float(s.rpy[2])
        self.ground_z = s.foot_pos[:, 2] - FOOT_RADIUS_M
        self.liftoff_pos = s.foot_pos.copy()
        self.landing = s.foot_pos.copy()
        self.forces = np.zeros((4, 3))
        self._qp_count = 0
        self._last_stance_l = [True] * 4
        self._g_tau = self.kin.gravity_torques(s.q, s.base_quat)
        self._step_count = 0
        self._tau_ff = np.zeros((4, 3))
        self._Kq = np.zeros((4, 3, 3))
        self._Dq = np.zeros((4, 3, 3))
        self._q_des = s.q.copy()

    @property
    def stance_mask(self) -> np.ndarray:
        """(4,) bool: legs the controller treats as in stance now."""
        return self.gait.mode == STANCE

    def planned_stance(self) -> np.ndarray:
        """(4,) bool: the gait clock's planned stance."""
        return self.gait.planned_stance()

    def phases(self) -> np.ndarray:
        """(4,) gait phases in [0, 1)."""
        return self.gait.phases()

    # --- one step -----------------------------------------------------------------------
    def _contact_estimate(self, s: RobotState) -> np.ndarray:
        """(4,) upward foot force (world z, N) estimated from the commanded torques."""
        rhs = (self._g_tau - s.tau).reshape(4, 3, 1)
        try:
            f_b = solve(s.foot_jacobians_base.transpose(0, 2, 1), rhs)[:, :, 0]
        except np.linalg.LinAlgError:
            return np.zeros(4)
        return f_b @ s.rot[2]

    def step(self) -> RobotState | None:
        """One physics step: a control tick every ``control_every`` steps, then the joint law.

        The joint law tau = tau_ff + Kq (q_des - q) - Dq dq (per leg, 3 x 3 gains) runs
        every step; returns the state read at a control tick, else None.
        """
        s = None
        if self._step_count % self._control_every == 0:
            s = self._read_state()
            self.state = s
            self._control_tick(s)
            q, dq = s.q, s.dq
        else:
            q, dq = self.robot.read_joints()
        self._step_count += 1
        self.robot._command_torques(self._joint_law(q, dq, s is not None))  # apply_torques without its checks
        self.robot.step_simulation()
        return s

    def _read_state(self) -> RobotState:
        """The state a control tick reads (:meth:`Go2Robot.read_state`)."""
        return self.robot.read_state()

    def _joint_law(self, q: np.ndarray, dq: np.ndarray, at_tick: bool) -> np.ndarray:
        """(12,) float64 tau = tau_ff + Kq (q_des - q) - Dq dq; at a control tick q_des is the q
        just read, so the Kq term is zero and is left out."""
        if at_tick:
            tau = self._tau_ff - (self._Dq @ dq.reshape(4, 3, 1))[:, :, 0]
        else:
            e = (self._q_des - q).reshape(4, 3, 1)
            tau = self._tau_ff + ((self._Kq @ e) - (self._Dq @ dq.reshape(4, 3, 1)))[:, :, 0]
        return tau.reshape(12)

    def _control_tick(self, s: RobotState) -> None:
        """Gait, stance QP and swing targets; sets the joint law's terms.

        Scalar and per-leg arithmetic runs on plain floats (the same operations in the same
        order as numpy's elementwise ones, so the same numbers); matrix products and
        solves stay numpy calls of the same shapes.
        """
        c = self.config
        gcfg = self.gait.config
        dt = self.dt * c.control_every
        cmd = self.command.tolist()
        ramped = self.ramped.tolist()
        acc = self._acc_step_list
        for a in range(3):
            ramped[a] += min(max(cmd[a] - ramped[a], -acc[a]), acc[a])
        self.ramped[:] = ramped
        vx, vy, wz = ramped
        walking = max(abs(cmd[0]), abs(cmd[1]), abs(cmd[2])) > 1e-3 or max(abs(vx), abs(vy), abs(wz)) > 1e-3
        self._g_tau = g_tau = self.kin._gravity_torques(s.q, s.base_quat)  # a state's float64 arrays
        fz_est = self._contact_estimate(s).tolist()
        feet = s.foot_pos.tolist()
        ground_z = self.ground_z.tolist()
        # touchdown: the legs feel the ground push, near where the ground is expected
        contact = [
            fz_est[i] > gcfg.contact_force_n and feet[i][2] - FOOT_RADIUS_M - ground_z[i] < c.contact_band_m
            for i in range(4)
        ]
        gait = self.gait
        mode_l, td, lo = gait.advance(dt, contact, walking)
        stance_l = [m == STANCE for m in mode_l]
        for i in range(4):
            if td[i]:
                z = feet[i][2] - FOOT_RADIUS_M
                self.ground_z[i] = min(max(z, ground_z[i] - c.max_ground_step_m), ground_z[i] + c.max_ground_step_m)
            if lo[i]:
                self.liftoff_pos[i] = s.foot_pos[i]

        R = s.rot
        Rl = R.tolist()
        bx, by, bz = s.base_pos.tolist()
        yaw = math.atan2(Rl[1][0], Rl[0][0])
        cy, sy = math.cos(yaw), math.sin(yaw)
        vdx, vdy = cy * vx - sy * vy, sy * vx + cy * vy
        # integrated command targets, clamped near the measured pose
        px, py = self.p_des.tolist()
        px += vdx * dt
        py += vdy * dt
        ex, ey = px - bx, py - by
        n = math.hypot(ex, ey)
        if n > c.max_pos_err_m:
            k = c.max_pos_err_m / n
            ex, ey = ex * k, ey * k
            px, py = bx + ex, by + ey
        self.p_des[0], self.p_des[1] = px, py
        self.yaw_des += wz * dt
        e_yaw = wrap_angle(self.yaw_des - yaw)
        e_yaw = min(max(e_yaw, -c.max_yaw_err_rad), c.max_yaw_err_rad)
        self.yaw_des = yaw + e_yaw

        J = s.foot_jacobians_base
        JT = J.transpose(0, 2, 1)
        # --- stance: QP forces, tau = -J^T R^T f ---
        if any(stance_l):
            if self._qp_count % c.qp_every == 0 or stance_l != self._last_stance_l:
                com_w = s.base_pos + R @ self.com_b
                g0, g1, g2, g3 = ground_z_now = self.ground_z.tolist()
                z_des = (((g0 + g1) + g2) + g3) / len(ground_z_now) + c.body_height_m  # numpy's mean, in order
                v = s.base_lin_vel.tolist()
                w = s.base_ang_vel.tolist()
                cd, sd = math.cos(yaw + e_yaw), math.sin(yaw + e_yaw)
                R_des = np.array([[cd, -sd, 0.0], [sd, cd, 0.0], [0.0, 0.0, 1.0]])
                rot_err = _rot_error(R_des, R)
                w_des = (0.0, 0.0, wz)
                kp_att, kd_att = self._kp_att, self._kd_att
                alpha = [kp_att[a] * rot_err[a] + kd_att[a] * (w_des[a] - w[a]) for a in range(3)]
                m = self.mass
                wrench = np.empty(6)
                wrench[0] = m * (c.kp_xy * ex + c.kd_xy * (vdx - v[0]))
                wrench[1] = m * (c.kp_xy * ey + c.kd_xy * (vdy - v[1]))
                wrench[2] = m * (c.kp_z * (z_des - bz) - c.kd_z * v[2] + G)
                wrench[3:] = R @ (self.inertia_b @ (R.T @ np.array(alpha)))
                self.forces = solve_stance_forces(c.qp, stance_l, s.foot_pos - com_w, wrench)
            self._qp_count += 1
        self._tau_ff = -(JT @ (self.forces @ R)[:, :, None])[:, :, 0]
        self._q_des = s.q
        self._last_stance_l = stance_l
        swing = [not x for x in stance_l]
        if not any(swing):
            self._Kq = self._Dq = np.zeros((4, 3, 3))
            return
        # --- swing: Raibert landing points, swing curve, Cartesian PD through J^T + gravity ---
        p_ref, v_ref = self._swing_references(s, mode_l, swing, cy, sy, vdx, vdy, wz)
        # Cartesian PD through J^T, held as a joint impedance until the next tick:
        # tau = g + J^T (Kp e_p + Kd v_ref,rel) + J^T Kp J (q_tick - q) - J^T Kd J dq
        # v_ref,rel = v_ref - v_base - w x (p_foot - p_base), rotated into the base frame
        vb = s.base_lin_vel.tolist()
        wx, wy, wzb = s.base_ang_vel.tolist()
        v_rel, e_p = [], []
        kp = c.swing_kp
        for i in range(4):
            fx, fy, fz = feet[i]
            rx, ry, rz = fx - bx, fy - by, fz - bz
            vr, pr = v_ref[i], p_ref[i]
            v_rel.append(
                [
                    vr[0] - vb[0] - (wy * rz - wzb * ry),
                    vr[1] - vb[1] - (wzb * rx - wx * rz),
                    vr[2] - vb[2] - (wx * ry - wy * rx),
                ]
            )
            e_p.append([kp * (pr[0] - fx), kp * (pr[1] - fy), kp * (pr[2] - fz)])
        F_b = np.array(e_p) @ R + c.swing_kd * (np.array(v_rel) @ R)
        tau_sw = (JT @ F_b[:, :, None])[:, :, 0] + g_tau.reshape(4, 3)
        sw = np.array(swing)[:, None]
        self._tau_ff = np.where(sw, tau_sw, self._tau_ff)
        JTJ = (JT @ J) * sw[:, :, None]
        self._Kq = c.swing_kp * JTJ
        self._Dq = c.swing_kd * JTJ

    def _swing_references(
        self,
        s: RobotState,
        mode: list[int],
        swing: list[bool],
        cy: float,
        sy: float,
        vdx: float,
        vdy: float,
        wz: float,
    ) -> tuple[list[list[float]], list[list[float]]]:
        """(4, 3) swing foot position and velocity references, world (zero on stance legs).

        Landing points follow the Raibert rule until 85 % of the swing, then freeze; a LATE
        leg keeps reaching down below its landing point.
        """
        c = self.config
        gcfg = self.gait.config
        gait = self.gait
        t_sw = gcfg.swing_s
        progress = gait.swing_progress_list()
        R = s.rot.tolist()
        bx, by, _ = s.base_pos.tolist()
        vbx, vby, _ = s.base_lin_vel.tolist()
        wx, wy, wzb = s.base_ang_vel.tolist()
        p_ref = [[0.0, 0.0, 0.0] for _ in range(4)]
        v_ref = [[0.0, 0.0, 0.0] for _ in range(4)]
        for i in range(4):
            if not swing[i]:
                continue
            u = progress[i]
            land = self.landing[i]
            if mode[i] == LATE:
                depth = min(gcfg.late_descent_m_s * (gait.t_s - gait.late_since_s[i]), gcfg.late_max_depth_m)
                p_ref[i] = [float(land[0]), float(land[1]), float(land[2] - depth)]
                v_ref[i] = [0.0, 0.0, -gcfg.late_descent_m_s]
                continue
            if u < 0.85:
                hx, hy = self._hips_xy[i]
                rx = R[0][0] * hx + R[0][1] * hy
                ry = R[1][0] * hx + R[1][1] * hy
                rz = R[2][0] * hx + R[2][1] * hy
                v_hip = (vbx + wy * rz - wzb * ry, vby + wzb * rx - wx * rz)
                v_hip_des = (vdx - wz * ry, vdy + wz * rx)
                hip_xy = (bx + cy * hx - sy * hy, by + sy * hx + cy * hy)
                lx, ly = raibert_landing_xy(
                    hip_xy, v_hip, v_hip_des, (1.0 - u) * t_sw, gcfg.stance_s, c.raibert_gain_s, c.max_foot_offset_m
                )
                land[0], land[1] = lx, ly
                land[2] = self.ground_z[i] + FOOT_RADIUS_M - 0.01
            p_ref[i], v_ref[i] = swing_point(u, self.liftoff_pos[i].tolist(), land.tolist(), gcfg.swing_height_m, t_sw)
        return p_ref, v_ref
