"""The control tick and the contact tracker compute the numbers they computed before issue 22.

Issue 22 restructured the control tick (plain floats for per-leg arithmetic, numpy's
gufuncs without their wrappers, one contact query per step) and the tracker (the
realised-force split reusing the sample's plane) without changing what they compute. This
test replays a walk and a session stream and compares them, bit for bit, with a recording
made by the code before the change (main at 206cc48, the per-leg numpy implementation):

    cd <checkout of 206cc48> && PYTHONPATH=$PWD python <this file> --record tests/data/tick_golden.npz

Only public APIs that both versions have are used here. The recording pins this machine's
floating-point results (PyBullet, OpenBLAS' kernels for this CPU); on another CPU the
physics itself may round differently, and the test then says so instead of passing.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from tests.helpers import assert_equal_to_recording

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "tick_golden.npz"


def walk_trajectory() -> dict[str, np.ndarray]:
    """Controller-only trot on flat friction 0.6: turns, a stop and a restart (1500 ticks)."""
    import pybullet as p

    from envs.go2.locomotion import TrotController
    from envs.go2.robot import Go2Robot
    from envs.world.sim import SimConfig, add_flat_ground, connect

    cid = connect(SimConfig())
    add_flat_ground(cid, 0.6)
    robot = Go2Robot(cid)
    ctrl = TrotController(robot)

    def advance(n: int) -> None:  # what the recording's Walker.step did (its fall check only reads)
        for _ in range(n):
            ctrl.step()

    robot.reset(0.0, 0.0, 0.0)
    ctrl.reset()
    advance(250)
    rec: dict[str, list] = {k: [] for k in ("q", "dq", "tau", "base_pos", "forces", "tau_ff", "Kq", "landing", "mode")}
    commands = {0: (0.5, 0.1, 0.3), 500: (0.7, -0.1, -0.2), 800: (0.0, 0.0, 0.0), 1100: (0.4, 0.0, 0.5)}
    for k in range(1500):
        if k in commands:
            ctrl.set_command(*commands[k])
        advance(2)
        if k % 25 == 0:
            s = ctrl.state
            for key, value in (
                ("q", s.q),
                ("dq", s.dq),
                ("tau", s.tau),
                ("base_pos", s.base_pos),
                ("forces", ctrl.forces),
                ("tau_ff", ctrl._tau_ff),
                ("Kq", ctrl._Kq),
                ("landing", ctrl.landing),
                ("mode", ctrl.gait.mode),
            ):
                rec[key].append(np.array(value))
    p.disconnect(cid)
    return {f"walk_{k}": np.array(v) for k, v in rec.items()}


def session_stream() -> dict[str, np.ndarray]:
    """A paper_sim session with the foot sensor (750 ticks), tracked in sensor and torque mode."""
    from envs.go2.kinematics import go2_urdf_path
    from envs.session import Go2Session, SessionConfig, proprio_mapping
    from envs.world.scenario import load_scenario
    from traversability.contacts.grf_realised import LegDynamicsGrf
    from traversability.contacts.proprio import ProprioSample
    from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

    trackers = {
        mode: ContactTracker(ContactTrackerConfig(contact_source=mode), realised_grf=LegDynamicsGrf(go2_urdf_path()))
        for mode in ("sensor", "torque")
    }
    out: dict[str, list] = {"state": [], "foot_force": []}
    outcomes: dict[str, list] = {mode: [] for mode in trackers}
    with Go2Session(load_scenario("paper_sim"), SessionConfig(camera=None)) as session:
        session.reset()
        for k in range(750):
            if k == 50:
                session.set_command(0.5, 0.0, 0.1)
            tick = session.tick(want_frame=False)
            sample = ProprioSample.from_mapping(proprio_mapping(tick.state, tick.foot_force))
            for mode, tracker in trackers.items():
                for o in tracker.update(sample):
                    outcomes[mode].append(
                        np.concatenate(
                            [
                                [o.foot, o.touchdown_s, o.liftoff_s, o.n_samples, o.n_force_samples],
                                o.y,
                                o.c,
                                [o.realised_mean_normal_grf_n, o.realised_traction_index],
                            ]
                        )
                    )
            if k % 10 == 0:
                s = tick.state
                out["state"].append(np.concatenate([s.q, s.dq, s.tau, s.base_pos, s.foot_pos.ravel()]))
                out["foot_force"].append(np.array(tick.foot_force.force_n))
    rec = {f"session_{k}": np.array(v) for k, v in out.items()}
    rec.update({f"outcomes_{mode}": np.array(v) for mode, v in outcomes.items()})
    return rec


def test_walk_equals_the_recording_bit_for_bit():
    recorded = np.load(GOLDEN)
    assert_equal_to_recording({k: recorded[k] for k in recorded.files if k.startswith("walk_")}, walk_trajectory())


def test_session_and_tracker_equal_the_recording_bit_for_bit():
    recorded = np.load(GOLDEN)
    now = session_stream()
    assert len(now["outcomes_sensor"]) > 20 and len(now["outcomes_torque"]) > 20  # contacts were closed
    assert_equal_to_recording({k: recorded[k] for k in recorded.files if not k.startswith("walk_")}, now)


if __name__ == "__main__":
    if len(sys.argv) != 3 or sys.argv[1] != "--record":
        raise SystemExit(f"usage: python {sys.argv[0]} --record OUT.npz")
    np.savez_compressed(sys.argv[2], **walk_trajectory(), **session_stream())
    print("recorded", sys.argv[2])
