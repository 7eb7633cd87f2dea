"""Robot wrapper, gait clock, stance QP, swing curve and the trot controller.

Quick tests walk a few seconds on a flat plane; the ``slow`` ones check the issue's
acceptance figures (20-60 s walks, paper_sim ramp and bump).
"""

from __future__ import annotations

import logging

import numpy as np
import pybullet as p
import pytest

from envs.go2.gait import LATE, STANCE, SWING, GaitClock, GaitConfig
from envs.go2.kinematics import nominal_q
from envs.go2.locomotion import ControllerConfig
from envs.go2.stance_qp import StanceQPConfig, solve_stance_forces
from envs.go2.swing import raibert_landing_xy, swing_point
from envs.session import Go2Session, SessionConfig
from envs.world.sim import SimConfig
from envs.world.terrain import build_flat_world

BARE = SessionConfig(camera=None, foot_sensor=None)  # robot and controller only


@pytest.fixture
def flat():
    """Factory: a session on a flat plane of the given friction, the Go2 standing at the origin."""
    sessions = []

    def make(friction: float = 1.1):
        session = Go2Session(None, BARE, world=build_flat_world(friction))
        sessions.append(session)
        session.reset()
        return session.client_id, session.robot, session

    yield make
    for session in sessions:
        session.close()


def _steps(session: Go2Session, n: int) -> bool:
    """Advance ``n`` physics steps (whole control ticks); False once fallen."""
    for _ in range(n // session.config.controller.control_every):
        session.tick()
    return not session.fallen


def _walk(session: Go2Session, cmd, seconds: float, settle_s: float = 1.0, skip_s: float = 0.0):
    """Settle, then walk; returns (|error| per tick (n, 3) after ``skip_s``, states)."""
    tick = session.control_dt_s
    _steps(session, int(round(settle_s / session.robot.time_step_s)))
    session.set_command(*cmd)
    errs, states = [], []
    for k in range(int(round(seconds / tick))):
        s = session.tick().state
        states.append(s)
        if k * tick >= skip_s:
            v = s.rot.T @ s.base_lin_vel  # roll/pitch are small: base frame ~ yaw frame
            errs.append([v[0] - cmd[0], v[1] - cmd[1], s.base_ang_vel[2] - cmd[2]])
    return np.abs(np.asarray(errs)), states


# --- robot ---------------------------------------------------------------------------


def test_reset_reports_the_urdf_base_frame_not_the_com(flat):
    cid, robot, _ = flat()
    s = robot.reset(1.0, -2.0, 0.7, z=0.5)
    assert np.allclose(s.base_pos, [1.0, -2.0, 0.5], atol=1e-9)
    assert s.rpy == pytest.approx([0.0, 0.0, 0.7], abs=1e-6)
    com, _ = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=cid)
    assert np.linalg.norm(np.asarray(com) - s.base_pos) > 0.01  # the COM is elsewhere
    links = p.getLinkStates(robot.body_id, robot.foot_link_ids, computeForwardKinematics=1, physicsClientId=cid)
    assert np.allclose(s.foot_pos, [l[4] for l in links], atol=1e-6)
    assert np.allclose(s.q, nominal_q())


def test_torques_are_clamped_and_recorded(flat):
    _, robot, _ = flat()
    tau = robot.apply_torques(np.full(12, 100.0))
    assert np.allclose(tau, robot.effort_limits)
    assert np.allclose(robot.read_state().tau, robot.effort_limits)
    with pytest.raises(ValueError, match="shape"):
        robot.apply_torques(np.zeros(5))


def test_standing_ground_truth_forces_carry_the_weight(flat):
    _, robot, session = flat()
    _steps(session, 500)
    forces, touching, bodies = robot.contact_forces_ground_truth()
    assert touching.all() and (bodies >= 0).all()
    assert forces[:, 2].sum() == pytest.approx(robot.total_mass * 9.81, rel=0.05)


def test_ground_truth_friction_opposes_a_push(flat):
    cid, robot, session = flat()
    _steps(session, 250)
    total = np.zeros(3)
    for k in range(100):
        p.applyExternalForce(robot.body_id, -1, [30.0, 0.0, 0.0], [0.0, 0.0, 0.0], p.LINK_FRAME, physicsClientId=cid)
        session.controller.step()  # one physics step: the push lasts one step
        if k >= 50:
            total += robot.contact_forces_ground_truth()[0].sum(axis=0)
    mean = total / 50
    assert mean[0] == pytest.approx(-30.0, abs=6.0)
    assert mean[2] == pytest.approx(robot.total_mass * 9.81, rel=0.05)


def test_fall_is_detected_and_reported(flat, caplog):
    cid, robot, session = flat()
    robot.reset(0.0, 0.0, 0.0, z=0.3)
    session.controller.reset()
    quat = p.getQuaternionFromEuler([1.4, 0.0, 0.0])
    com, _ = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=cid)
    p.resetBasePositionAndOrientation(robot.body_id, com, quat, physicsClientId=cid)
    with caplog.at_level(logging.WARNING, logger="envs.session"):
        ok = _steps(session, 50)
    assert not ok and session.fallen and session.falls == 1
    assert "fell" in caplog.text
    session.recover()
    assert not session.fallen and session.falls == 1 and session.interventions == 1


# --- pieces --------------------------------------------------------------------------


def test_stance_qp_respects_friction_and_tracks_the_wrench():
    cfg = StanceQPConfig(friction=0.4)
    r = np.array([[0.19, 0.14, -0.3], [0.19, -0.14, -0.3], [-0.19, 0.14, -0.3], [-0.19, -0.14, -0.3]])
    stance = np.array([True, False, False, True])
    wrench = np.array([20.0, -5.0, 150.0, 0.0, 0.0, 0.0])
    f = solve_stance_forces(cfg, stance, r, wrench)
    assert np.allclose(f[~stance], 0.0)
    assert np.all(f[stance, 2] >= cfg.f_min_n - 1e-6)
    assert np.all(np.abs(f[stance, :2]) <= cfg.friction * f[stance, 2:3] + 1e-6)
    # four feet: the requested net force is met exactly
    f4 = solve_stance_forces(cfg, np.ones(4, dtype=bool), r, wrench)
    assert f4.sum(axis=0) == pytest.approx(wrench[:3], abs=0.5)
    assert np.all(np.abs(f4[:, :2]) <= cfg.friction * f4[:, 2:3] + 1e-6)
    # asking for more traction than the pyramid allows saturates it
    f2 = solve_stance_forces(cfg, np.ones(4, dtype=bool), r, np.array([200.0, 0.0, 150.0, 0, 0, 0]))
    assert f2[:, 0].sum() == pytest.approx(cfg.friction * f2[:, 2].sum(), rel=1e-3)


def test_swing_curve_ends_apex_and_velocity():
    a, b = [0.0, 0.0, 0.02], [0.15, 0.05, 0.04]

    def at(u):
        pos, vel = swing_point(u, a, b, 0.08, 0.2)
        return np.asarray(pos), np.asarray(vel)

    p0, v0 = at(0.0)
    p1, v1 = at(1.0)
    pm, _ = at(0.5)
    assert np.allclose(p0, a) and np.allclose(p1, b)
    assert np.allclose(v0, 0.0) and np.allclose(v1, 0.0)
    assert pm[2] == pytest.approx(0.04 + 0.08)
    u, du = 0.3, 1e-6
    pa, va = at(u)
    pb, _ = at(u + du)
    assert np.allclose((pb - pa) / (du * 0.2), va, atol=1e-4)
    with pytest.raises(ValueError, match="duration"):
        swing_point(0.5, a, b, 0.08, 0.0)


def test_raibert_landing_leads_the_hip_and_is_clipped():
    land = raibert_landing_xy((0.0, 0.0), (0.5, 0.0), (0.5, 0.0), 0.1, 0.25, 0.05, 0.15)
    assert land == pytest.approx((0.05 + 0.0625, 0.0))
    far = raibert_landing_xy((0.0, 0.0), (5.0, 0.0), (0.0, 0.0), 0.0, 0.25, 0.05, 0.15)
    assert far[0] == pytest.approx(0.15)


def test_gait_trot_pairs_and_early_late_contact():
    cfg = GaitConfig(period_s=0.4, duty=0.6, late_max_s=0.04)
    g = GaitClock(cfg)
    no = np.zeros(4, dtype=bool)
    g.advance(0.01, no, walking=True)
    assert list(g.mode) == [STANCE, STANCE, STANCE, STANCE]  # FR/RL still in their stance
    # run to mid-swing of FR/RL
    while g.swing_progress()[1] < 0.3 or g.phases()[1] < cfg.duty:
        g.advance(0.01, no, walking=True)
    assert g.mode[1] == SWING and g.mode[2] == SWING and g.mode[0] == STANCE
    # early contact past the early-contact progress ends the swing, and holds stance
    while g.swing_progress()[1] < cfg.early_contact_progress:
        g.advance(0.01, no, walking=True)
    g.advance(0.01, np.array([False, True, False, False]), walking=True)
    assert g.mode[1] == STANCE and g.touchdown_event[1] and g.mode[2] == SWING
    g.advance(0.01, no, walking=True)
    assert g.mode[1] == STANCE  # no immediate liftoff after an early touchdown
    # late: RL reaches planned stance without contact -> LATE, then STANCE after late_max_s
    while g.mode[2] == SWING:
        g.advance(0.01, no, walking=True)
    assert g.mode[2] == LATE
    for _ in range(5):
        g.advance(0.01, no, walking=True)
    assert g.mode[2] == STANCE
    assert g.mode[1] == STANCE  # FR's stance runs until its planned liftoff


def test_config_checks():
    with pytest.raises(ValueError, match="duty"):
        GaitConfig(duty=0.1)
    with pytest.raises(ValueError, match="qp_every"):
        ControllerConfig(qp_every=0)
    with pytest.raises(ValueError, match="time_step_s"):
        SimConfig(time_step_s=0.05)


# --- controller (short walks) --------------------------------------------------------


def test_command_ramp_limits_acceleration(flat):
    _, robot, session = flat()
    ctrl = session.controller
    session.set_command(1.0, 0.0, 0.0)
    session.tick()
    tick = robot.time_step_s * ctrl.config.control_every
    assert ctrl.ramped[0] == pytest.approx(ctrl.config.max_acc[0] * tick)
    session.set_command(5.0, 0.0, 0.0)
    assert ctrl.command[0] == ctrl.config.max_cmd[0]


def test_stands_still_on_zero_command(flat):
    _, robot, session = flat()
    start = robot.read_state().base_pos.copy()
    err, states = _walk(session, (0.0, 0.0, 0.0), 3.0)
    end = states[-1].base_pos
    assert np.hypot(*(end - start)[:2]) < 0.02
    assert abs(end[2] - session.controller.config.body_height_m) < 0.03
    assert session.falls == 0 and err.max() < 0.05


def test_trots_forward_at_half_a_metre_per_second(flat):
    _, robot, session = flat(1.1)
    err, states = _walk(session, (0.5, 0.0, 0.0), 4.0, skip_s=1.0)
    assert session.falls == 0
    assert err[:, 0].mean() < 0.05
    assert states[-1].base_pos[0] > 1.2
    # feet alternate in trot pairs
    assert session.controller.gait.config.offsets == (0.0, 0.5, 0.5, 0.0)


def test_turns_in_place(flat):
    _, robot, session = flat(1.1)
    err, states = _walk(session, (0.0, 0.0, 0.6), 4.0, skip_s=1.0)
    assert session.falls == 0
    assert err[:, 2].mean() < 0.1
    assert np.hypot(*states[-1].base_pos[:2]) < 0.15


# --- acceptance (slow) -----------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(
    "cmd, axis, tol", [((0.5, 0.0, 0.0), 0, 0.05), ((0.0, 0.2, 0.0), 1, 0.05), ((0.0, 0.0, 0.6), 2, 0.1)]
)
def test_flat_tracking_over_20_s(flat, cmd, axis, tol):
    _, _, session = flat(1.1)
    err, _ = _walk(session, cmd, 20.0, settle_s=2.0)
    assert session.falls == 0
    assert err[:, axis].mean() <= tol


@pytest.mark.slow
def test_zero_command_drift_over_10_s(flat):
    _, robot, session = flat(1.1)
    _steps(session, 1000)
    start = session.state.base_pos.copy()
    _walk(session, (0.0, 0.0, 0.0), 10.0, settle_s=0.0)
    assert np.hypot(*(session.state.base_pos - start)[:2]) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("friction, speed", [(0.45, 0.5), (0.3, 0.3), (0.2, 0.3)])
def test_low_friction_60_s_without_falling(flat, friction, speed):
    _, _, session = flat(friction)
    _, states = _walk(session, (speed, 0.0, 0.0), 60.0)
    assert session.falls == 0
    assert states[-1].base_pos[0] > 0.8 * speed * 60.0


@pytest.mark.slow
@pytest.mark.parametrize("start, end_x", [((14.8, 10.0, 0.0), 18.5), ((8.0, 16.8, 0.0), 12.3)])
def test_paper_sim_ramp_and_bump_at_0_4(start, end_x):
    from envs.world.scenario import load_scenario

    with Go2Session(load_scenario("paper_sim"), BARE) as session:
        session.reset(start)
        _walk(session, (0.4, 0.0, 0.0), 12.0)
        assert session.falls == 0
        assert session.state.base_pos[0] > end_x
