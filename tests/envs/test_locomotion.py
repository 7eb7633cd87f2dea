"""Robot wrapper, gait clock, stance QP, swing curve and the trot controller.

Quick tests walk a few seconds on a flat plane; the ``slow`` ones check the issue's
acceptance figures (20-60 s walks, paper_sim ramp and bump).
"""

from __future__ import annotations

import json
import logging
import math

import numpy as np
import pybullet as p
import pytest

from envs.go2.gait import LATE, STANCE, SWING, GaitClock, GaitConfig
from envs.go2.kinematics import nominal_q
from envs.go2.locomotion import ControllerConfig, TrotController, Walker
from envs.go2.robot import Go2Robot
from envs.go2.stance_qp import StanceQPConfig, solve_stance_forces
from envs.go2.swing import raibert_landing_xy, swing_point
from envs.world.sim import SimConfig, add_flat_ground, connect


@pytest.fixture
def flat():
    """Factory: a DIRECT client with a flat plane of the given friction and a Walker."""
    clients = []

    def make(friction: float = 1.1):
        cid = connect(SimConfig())
        clients.append(cid)
        add_flat_ground(cid, friction)
        robot = Go2Robot(cid)
        walker = Walker(robot, TrotController(robot))
        walker.reset(0.0, 0.0, 0.0)
        return cid, robot, walker

    yield make
    for cid in clients:
        p.disconnect(cid)


def _walk(walker: Walker, cmd, seconds: float, settle_s: float = 1.0, skip_s: float = 0.0):
    """Settle, then walk; returns (|error| per tick (n, 3) after ``skip_s``, states)."""
    tick = walker.robot.time_step_s * walker.controller.config.control_every
    ce = walker.controller.config.control_every
    walker.step(int(round(settle_s / walker.robot.time_step_s)))
    walker.set_command(*cmd)
    errs, states = [], []
    for k in range(int(round(seconds / tick))):
        walker.step(ce)
        s = walker.state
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
    _, robot, walker = flat()
    walker.step(500)
    forces, touching, bodies = robot.contact_forces_ground_truth()
    assert touching.all() and (bodies >= 0).all()
    assert forces[:, 2].sum() == pytest.approx(robot.total_mass * 9.81, rel=0.05)


def test_ground_truth_friction_opposes_a_push(flat):
    cid, robot, walker = flat()
    walker.step(250)
    total = np.zeros(3)
    for k in range(100):
        p.applyExternalForce(robot.body_id, -1, [30.0, 0.0, 0.0], [0.0, 0.0, 0.0], p.LINK_FRAME, physicsClientId=cid)
        walker.step(1)
        if k >= 50:
            total += robot.contact_forces_ground_truth()[0].sum(axis=0)
    mean = total / 50
    assert mean[0] == pytest.approx(-30.0, abs=6.0)
    assert mean[2] == pytest.approx(robot.total_mass * 9.81, rel=0.05)


def test_fall_is_detected_and_reported(flat, caplog):
    cid, robot, walker = flat()
    robot.reset(0.0, 0.0, 0.0, z=0.3)
    walker.controller.reset()
    quat = p.getQuaternionFromEuler([1.4, 0.0, 0.0])
    com, _ = p.getBasePositionAndOrientation(robot.body_id, physicsClientId=cid)
    p.resetBasePositionAndOrientation(robot.body_id, com, quat, physicsClientId=cid)
    with caplog.at_level(logging.WARNING, logger="envs.go2.locomotion"):
        ok = walker.step(50)
    assert not ok and walker.fallen and walker.falls == 1
    assert "fell" in caplog.text
    walker.reset(0.0, 0.0, 0.0)
    assert not walker.fallen and walker.falls == 1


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
    _, robot, walker = flat()
    ctrl = walker.controller
    walker.set_command(1.0, 0.0, 0.0)
    walker.step(ctrl.config.control_every)
    tick = robot.time_step_s * ctrl.config.control_every
    assert ctrl.ramped[0] == pytest.approx(ctrl.config.max_acc[0] * tick)
    walker.set_command(5.0, 0.0, 0.0)
    assert ctrl.command[0] == ctrl.config.max_cmd[0]


def test_stands_still_on_zero_command(flat):
    _, robot, walker = flat()
    start = robot.read_state().base_pos.copy()
    err, states = _walk(walker, (0.0, 0.0, 0.0), 3.0)
    end = states[-1].base_pos
    assert np.hypot(*(end - start)[:2]) < 0.02
    assert abs(end[2] - walker.controller.config.body_height_m) < 0.03
    assert walker.falls == 0 and err.max() < 0.05


def test_trots_forward_at_half_a_metre_per_second(flat):
    _, robot, walker = flat(1.1)
    err, states = _walk(walker, (0.5, 0.0, 0.0), 4.0, skip_s=1.0)
    assert walker.falls == 0
    assert err[:, 0].mean() < 0.05
    assert states[-1].base_pos[0] > 1.2
    # feet alternate in trot pairs
    assert walker.controller.gait.config.offsets == (0.0, 0.5, 0.5, 0.0)


def test_turns_in_place(flat):
    _, robot, walker = flat(1.1)
    err, states = _walk(walker, (0.0, 0.0, 0.6), 4.0, skip_s=1.0)
    assert walker.falls == 0
    assert err[:, 2].mean() < 0.1
    assert np.hypot(*states[-1].base_pos[:2]) < 0.15


def test_walk_cli_writes_summary(tmp_path):
    from scripts.cli import main

    out = tmp_path / "walk"
    assert (
        main(["walk", "--friction", "0.6", "--duration", "2", "--settle", "0.5", "--cmd", "0.4,0,0", "--out", str(out)])
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    for key in ("sim_s", "wall_s", "rtf", "falls", "tracking", "per_surface"):
        assert key in summary
    assert set(summary["tracking"]) == {"vx_mae", "vy_mae", "wz_mae"}
    surf = summary["per_surface"]["flat_mu0.6"]
    assert surf["touchdowns"] > 10 and surf["planar_slip_m"]["median"] > 0
    assert summary["falls"] == 0 and (out / "velocity.png").stat().st_size > 1000


def test_walk_cli_refuses_bad_input(tmp_path):
    from scripts.cli import main

    assert main(["walk", "--friction", "1", "--duration", "1", "--cmd", "0.4,0", "--out", str(tmp_path)]) == 2
    assert main(["walk", "--friction", "-1", "--duration", "1", "--cmd", "0,0,0", "--out", str(tmp_path)]) == 2


# --- acceptance (slow) -----------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize(
    "cmd, axis, tol", [((0.5, 0.0, 0.0), 0, 0.05), ((0.0, 0.2, 0.0), 1, 0.05), ((0.0, 0.0, 0.6), 2, 0.1)]
)
def test_flat_tracking_over_20_s(flat, cmd, axis, tol):
    _, _, walker = flat(1.1)
    err, _ = _walk(walker, cmd, 20.0, settle_s=2.0)
    assert walker.falls == 0
    assert err[:, axis].mean() <= tol


@pytest.mark.slow
def test_zero_command_drift_over_10_s(flat):
    _, robot, walker = flat(1.1)
    walker.step(1000)
    start = walker.state.base_pos.copy()
    _walk(walker, (0.0, 0.0, 0.0), 10.0, settle_s=0.0)
    assert np.hypot(*(walker.state.base_pos - start)[:2]) < 0.05


@pytest.mark.slow
@pytest.mark.parametrize("friction, speed", [(0.45, 0.5), (0.3, 0.3), (0.2, 0.3)])
def test_low_friction_60_s_without_falling(flat, friction, speed):
    _, _, walker = flat(friction)
    _, states = _walk(walker, (speed, 0.0, 0.0), 60.0)
    assert walker.falls == 0
    assert states[-1].base_pos[0] > 0.8 * speed * 60.0


@pytest.mark.slow
@pytest.mark.parametrize("start, end_x", [((14.8, 10.0, 0.0), 18.5), ((8.0, 16.8, 0.0), 12.3)])
def test_paper_sim_ramp_and_bump_at_0_4(start, end_x):
    from envs.world.scenario import load_scenario
    from envs.world.sim import configure
    from envs.world.terrain import build_world

    cid = connect(SimConfig())
    try:
        world = build_world(load_scenario("paper_sim"), cid)
        configure(cid, SimConfig())
        gt = world.ground_truth
        robot = Go2Robot(cid, ground_height=lambda x, y: float(gt.height_at(x, y)))
        walker = Walker(robot, TrotController(robot))
        walker.reset(*start)
        _walk(walker, (0.4, 0.0, 0.0), 12.0)
        assert walker.falls == 0
        assert walker.state.base_pos[0] > end_x
        world.close()
    finally:
        p.disconnect(cid)


@pytest.mark.slow
def test_slip_grows_on_low_friction(tmp_path):
    from scripts.cli import main

    med = {}
    for mu in (1.1, 0.45, 0.3):
        out = tmp_path / f"mu{mu}"
        assert main(["walk", "--friction", str(mu), "--duration", "20", "--cmd", "0.5,0,0", "--out", str(out)]) == 0
        surf = json.loads((out / "summary.json").read_text())["per_surface"][f"flat_mu{mu:g}"]
        med[mu] = (
            surf["planar_slip_m"]["median"],  # the one stance definition: the tracker, from the foot sensor
            surf["ground_truth"]["touchdown_lag_s"]["median"],  # tracker touchdown - first physical contact
        )
    assert med[0.45][0] > 1.5 * med[1.1][0]
    assert med[0.3][0] >= 2.0 * med[1.1][0]  # the friction quick and stream use doubles it
    # touchdown at the first physical contact (within one 4 ms control tick), so the slide is counted
    assert all(abs(m[1]) <= 0.004 for m in med.values()), med
    assert math.isfinite(med[0.45][0])


def test_walk_cli_on_a_scenario_names_its_surfaces(tmp_path):
    from scripts.cli import main

    out = tmp_path / "quick"
    assert (
        main(
            [
                "walk",
                "--scenario",
                "quick",
                "--duration",
                "3",
                "--settle",
                "0.5",
                "--start",
                "2.4,3.0,0",
                "--cmd",
                "0.5,0,0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["world"] == {"scenario": "quick"} and summary["falls"] == 0
    # starts on the floor and walks onto the ice patch (x >= 3)
    assert {"floor", "ice"} <= set(summary["per_surface"])
