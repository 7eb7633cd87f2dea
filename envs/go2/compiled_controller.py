"""The trot controller with its control tick compiled (numba): the same control law, faster.

:class:`CompiledTrotController` is :class:`envs.go2.locomotion.TrotController` with the
state read, the control tick and the joint law replaced by the kernels of
:mod:`envs.go2.leg_kernels` (the state read) and :mod:`envs.go2.tick_kernels` (the tick and the
joint law). The gait clock (:class:`envs.go2.gait.GaitClock`) and the
stance QP solver (quadprog) are the reference's own. It agrees with the reference to
rounding, tick by tick (``tests/envs/test_compiled_controller.py``), but not bit for bit,
and a walk is a chaotic system: over seconds the two controllers' trajectories part as two
nearby starting states would. So the reference stays the default
(``ControllerConfig.backend: reference``), and every figure of the project's reports comes
from it; ``backend: compiled`` is for runs whose numbers need not match those reports.
"""

from __future__ import annotations

import time

import numpy as np

from envs.go2 import leg_kernels as L
from envs.go2 import tick_kernels as K
from envs.go2.gait import LATE, STANCE, GaitConfig
from envs.go2.kinematics import FOOT_RADIUS_M, GRAVITY_M_S2
from envs.go2.locomotion import ControllerConfig, G, TrotController
from envs.go2.robot import Go2Robot, RobotState, _new_state
from envs.go2.stance_qp import forces_from_normal_equations


class CompiledTrotController(TrotController):
    """:class:`TrotController` whose state read, control tick and joint law are compiled.

    The public state (``command``, ``ramped``, ``state``, ``gait``, ``forces``,
    ``landing``, ...) is the reference's, with the same meaning; ``step`` returns the
    :class:`RobotState` read at a control tick (foot positions and Jacobians from the
    compiled kinematics) or None.
    """

    def __init__(
        self, robot: Go2Robot, gait: GaitConfig = GaitConfig(), config: ControllerConfig = ControllerConfig()
    ) -> None:
        self._legs = L.leg_model(robot.kin)
        inv_pos, inv_quat = robot._inv_inertial
        self._inv_pos = np.asarray(inv_pos, dtype=float)
        self._inv_quat = np.asarray(inv_quat, dtype=float)
        super().__init__(robot, gait, config)
        c, g = config, self.gait.config
        P = np.empty(K.N_PARAMS)
        P[K.P_SWING_S], P[K.P_STANCE_S] = g.swing_s, g.stance_s
        P[K.P_RAIBERT], P[K.P_MAX_OFFSET] = c.raibert_gain_s, c.max_foot_offset_m
        P[K.P_LATE_DESCENT], P[K.P_LATE_DEPTH] = g.late_descent_m_s, g.late_max_depth_m
        P[K.P_SWING_HEIGHT], P[K.P_SWING_KP], P[K.P_SWING_KD] = g.swing_height_m, c.swing_kp, c.swing_kd
        P[K.P_FOOT_R] = FOOT_RADIUS_M
        self._P = P
        self._gains = np.array([c.kp_xy, c.kd_xy, c.kp_z, c.kd_z, *c.kp_att, *c.kd_att], dtype=float)
        self._limits = np.array([c.max_ground_step_m, c.max_pos_err_m, c.max_yaw_err_rad])
        self._weights = np.asarray(c.qp.weights, dtype=float)
        self._hips = np.array(self._hips_xy, dtype=float)
        t0 = time.perf_counter()
        self._load_kernels()
        #: wall time of compiling or loading (numba's cache) the kernels at construction, ms
        self.kernel_load_ms = 1e3 * (time.perf_counter() - t0)

    def _load_kernels(self) -> None:
        """Compile or load every kernel now, not in the first control tick: one tick on the
        current state without commanding the robot, then :meth:`reset` (nothing of it is kept)."""
        s = self.read_state()
        self._control_tick(s)
        self._joint_law(s.q, s.dq, True)
        self.reset()

    # --- reads ------------------------------------------------------------------------
    def read_state(self) -> RobotState:
        """The robot's state as :meth:`Go2Robot.read_state` gives it, from the compiled kinematics;
        also sets the gravity torques of the tick (``_g_tau``)."""
        r = self.robot
        q, dq, com, com_quat, v_com, w = r.read_raw()
        w = np.array(w)
        pos, quat, R, vel, feet_w, feet_b, jac, g_tau = L.base_and_legs(
            np.array(com),
            np.array(com_quat),
            np.array(v_com),
            w,
            self._inv_pos,
            self._inv_quat,
            q,
            *self._legs,
            GRAVITY_M_S2,
        )
        self._g_tau = g_tau
        return _new_state(r._steps * r.time_step_s, q, dq, r._tau, pos, quat, vel, w, feet_w, jac, feet_b, R)

    _read_state = read_state  # what TrotController.step reads at a control tick

    # --- one step: TrotController.step, with these joint law and control tick ---------------
    def _joint_law(self, q: np.ndarray, dq: np.ndarray, at_tick: bool) -> np.ndarray:
        return K.joint_law(self._tau_ff, self._Kq, self._Dq, self._q_des, q, dq)

    def _control_tick(self, s: RobotState) -> None:
        """Gait, stance QP and swing targets (the reference's order); sets the joint law's terms.

        ``_g_tau`` must be the state's gravity torques (:meth:`read_state` sets them).
        """
        c = self.config
        gcfg = self.gait.config
        dt = self.dt * c.control_every
        walking, contact = K.contact_flags(
            self.command,
            self.ramped,
            self._acc_step,
            self._g_tau,
            s.tau,
            s.foot_jacobians_base,
            s.rot,
            s.foot_pos,
            self.ground_z,
            gcfg.contact_force_n,
            FOOT_RADIUS_M,
            c.contact_band_m,
        )
        gait = self.gait
        mode_l, td, lo = gait.advance(dt, contact.tolist(), walking)
        stance_l = [m == STANCE for m in mode_l]
        aux = K.tick_targets(
            np.array(td),
            np.array(lo),
            s.foot_pos,
            self.ground_z,
            self.liftoff_pos,
            s.rot,
            s.base_pos,
            self.ramped,
            dt,
            self.p_des,
            self.yaw_des,
            self._limits,
            FOOT_RADIUS_M,
        )
        self.yaw_des = float(aux[8])
        stance = np.array(stance_l)
        if any(stance_l):
            if self._qp_count % c.qp_every == 0 or stance_l != self._last_stance_l:
                self.forces = self._stance_forces(s, stance_l, stance, aux)
            self._qp_count += 1
        self._q_des = s.q
        self._last_stance_l = stance_l
        late = np.array([m == LATE for m in mode_l])
        K.leg_torques(
            self.forces,
            s.rot,
            s.foot_jacobians_base,
            self._g_tau,
            stance,
            late,
            np.array(gait.swing_progress_list()),
            gait.late_since_s,
            gait.t_s,
            self.landing,
            self.liftoff_pos,
            self.ground_z,
            self._hips,
            s.base_pos,
            s.base_lin_vel,
            s.base_ang_vel,
            s.foot_pos,
            aux,
            float(self.ramped[2]),
            self._P,
            self._tau_ff,
            self._Kq,
            self._Dq,
        )

    def _stance_forces(self, s: RobotState, stance_l: list[bool], stance: np.ndarray, aux: np.ndarray) -> np.ndarray:
        """(4, 3) stance QP forces (world, N): the compiled normal equations, solved as the reference solves
        its own (:func:`envs.go2.stance_qp.forces_from_normal_equations`: quadprog)."""
        c, qp = self.config, self.config.qp
        g0, g1, g2, g3 = self.ground_z.tolist()
        z_des = (((g0 + g1) + g2) + g3) / 4.0 + c.body_height_m
        wrench, Gm, a = K.stance_qp_terms(
            stance,
            s.foot_pos,
            s.base_pos,
            s.rot,
            self.com_b,
            self.inertia_b,
            s.base_lin_vel,
            s.base_ang_vel,
            z_des,
            aux,
            float(self.ramped[2]),
            self._gains,
            self.mass,
            self._weights,
            qp.regularisation,
            G,
        )
        legs = [i for i, x in enumerate(stance_l) if x]
        return forces_from_normal_equations(qp, legs, Gm, a, wrench[2])
