"""ContactTracker against PyBullet's ground truth: a Go2 trotting at 0.3 m/s on flat friction 1.1.

Issue 4, "Done when": the estimated normal GRF averaged over each stance is within 15 % of
the simulator's contact normal force averaged over the same stance (median over contacts);
touchdown and liftoff times are within 10 ms of the simulator's contact events; planar
slip matches the simulator's foot displacement within 2 mm. The robot's ``RobotState`` is
turned into a :class:`ProprioSample` here (no contact flags: detection from the torques).
About 4.5 s of simulated time, a few seconds of wall time.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("pinocchio")

from traversability.contacts.proprio import ProprioSample  # noqa: E402
from traversability.contacts.tracker import ContactTracker  # noqa: E402

WALK_S = 4.0
DT = 0.002


def to_sample(state) -> ProprioSample:
    return ProprioSample(
        stamp_s=state.stamp_s,
        q=state.q,
        dq=state.dq,
        tau=state.tau,
        base_pos_odom=state.base_pos,
        base_quat_odom=state.base_quat,
        base_lin_vel_odom=state.base_lin_vel,
        base_ang_vel_odom=state.base_ang_vel,
        foot_pos_odom=state.foot_pos,
        foot_jacobians_base=state.foot_jacobians_base,
    )


@pytest.fixture(scope="module")
def walk():
    import pybullet as p

    from envs.session import Go2Session, SessionConfig
    from envs.world.sim import SimConfig
    from envs.world.terrain import build_flat_world

    config = SessionConfig(sim=SimConfig(time_step_s=DT), camera=None, foot_sensor=None)
    session = Go2Session(None, config, world=build_flat_world(1.1))
    cid, robot = session.client_id, session.robot
    try:
        session.reset()
        for _ in range(250 // config.controller.control_every):
            session.tick()  # settle on four feet
        assert not session.fallen
        session.set_command(0.3, 0.0, 0.0)
        tracker = ContactTracker(robot_mass_kg=robot.total_mass)
        stamps, gt_fn, gt_contact, link_pos, outcomes = [], [], [], [], []
        for _ in range(int(WALK_S / DT)):
            session.controller.step()  # one physics step
            # after the step: q at the new time, tau = the torque applied during the step,
            # and the contacts that step produced
            state = robot.read_state()
            forces, in_contact, _ = robot.contact_forces_ground_truth()
            links = p.getLinkStates(robot.body_id, robot.foot_link_ids, computeForwardKinematics=1, physicsClientId=cid)
            stamps.append(state.stamp_s)
            gt_fn.append(forces[:, 2])  # flat ground: the normal is +z
            gt_contact.append(in_contact)
            link_pos.append([link[4] for link in links])
            outcomes += tracker.update(to_sample(state))
        base_x = state.base_pos[0]
        assert not robot.is_fallen(state), "the Go2 fell"
    finally:
        session.close()
    return dict(
        t=np.array(stamps),
        gt_fn=np.array(gt_fn),
        gt_contact=np.array(gt_contact),
        link_pos=np.array(link_pos),
        outcomes=outcomes,
        distance_m=base_x,
    )


def _gt_events(t, contact):
    d = np.diff(contact.astype(int), axis=0)
    return ([t[1:][d[:, leg] == 1] for leg in range(4)], [t[1:][d[:, leg] == -1] for leg in range(4)])


def _stance_mask(t, o):
    return (t >= o.touchdown_s - 1e-9) & (t <= o.liftoff_s + 1e-9)


def test_the_walk_produces_contacts_for_every_simulated_step(walk):
    assert walk["distance_m"] > 0.8  # ~0.3 m/s for 4 s, after the ramp
    outcomes = walk["outcomes"]
    td_gt, lo_gt = _gt_events(walk["t"], walk["gt_contact"])
    # every simulator stance that both starts and ends inside the recording is found once
    complete = [sum(1 for a in td_gt[leg] if np.any(lo_gt[leg] > a)) for leg in range(4)]
    found = [sum(1 for o in outcomes if o.foot == leg) for leg in range(4)]
    assert found == complete and sum(found) >= 24
    assert not any(o.rejected for o in outcomes)


def test_touchdown_and_liftoff_within_10ms_of_the_simulator(walk):
    td_gt, lo_gt = _gt_events(walk["t"], walk["gt_contact"])
    err_td = [np.min(np.abs(td_gt[o.foot] - o.touchdown_s)) for o in walk["outcomes"]]
    err_lo = [np.min(np.abs(lo_gt[o.foot] - o.liftoff_s)) for o in walk["outcomes"]]
    assert max(err_td) <= 0.010 + 1e-9, f"touchdown errors (s): {np.round(err_td, 3)}"
    assert max(err_lo) <= 0.010 + 1e-9, f"liftoff errors (s): {np.round(err_lo, 3)}"


def test_mean_normal_grf_within_15_percent_of_the_simulator(walk):
    t = walk["t"]
    ratios = [o.mean_normal_grf_n / walk["gt_fn"][_stance_mask(t, o), o.foot].mean() for o in walk["outcomes"]]
    assert abs(np.median(ratios) - 1.0) < 0.15, f"median ratio {np.median(ratios):.3f}"


def test_planar_slip_matches_the_simulators_foot_displacement(walk):
    t = walk["t"]
    for o in walk["outcomes"]:
        i0, i1 = np.flatnonzero(_stance_mask(t, o))[[0, -1]]
        sim_slip = np.linalg.norm(walk["link_pos"][i1, o.foot, :2] - walk["link_pos"][i0, o.foot, :2])
        assert abs(o.planar_slip_m - sim_slip) < 0.002
