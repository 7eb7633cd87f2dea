"""The compiled trot controller computes the reference's control law, to rounding.

:class:`envs.go2.compiled_controller.CompiledTrotController` replaces the reference's state
read (pinocchio), control tick and joint law (numpy) by numba kernels. These tests feed
both the same states, tick by tick, and compare what each computes; then walk each and
compare the walks. The reference itself is pinned bit for bit by ``test_tick_golden``.
"""

from __future__ import annotations

import copy

import numpy as np
import pinocchio as pin
import pytest

from envs.go2 import leg_kernels as L
from envs.go2 import tick_kernels as K
from envs.go2.compiled_controller import CompiledTrotController
from envs.go2.controllers import make_controller
from envs.go2.kinematics import Go2Kinematics
from envs.go2.locomotion import ControllerConfig, TrotController
from envs.session import Go2Session, SessionConfig
from envs.world.terrain import build_flat_world

BARE = SessionConfig(camera=None, foot_sensor=None)
#: what the two controllers carry from tick to tick
CARRIED = ("command", "ramped", "p_des", "ground_z", "liftoff_pos", "landing", "forces")
#: what a control tick sets
OUTPUTS = ("ramped", "p_des", "ground_z", "liftoff_pos", "landing", "forces", "_tau_ff", "_Kq", "_Dq")


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-9))


@pytest.fixture
def walking():
    """A reference session on flat friction 0.8, walking and turning, and a compiled
    controller on the same robot (it drives nothing until a test asks it to)."""
    session = Go2Session(None, BARE, world=build_flat_world(0.8))
    session.reset()
    session.set_command(0.5, 0.1, 0.3)
    fast = CompiledTrotController(session.robot, config=session.controller.config)
    yield session, fast
    session.close()


def test_make_controller_picks_the_backend_and_refuses_an_unknown_one():
    session = Go2Session(None, BARE, world=build_flat_world(0.8))
    try:
        assert type(session.controller) is TrotController
        fast = make_controller(session.robot, ControllerConfig(backend="compiled"))
        assert isinstance(fast, CompiledTrotController)
        assert fast.kernel_load_ms > 0
    finally:
        session.close()
    with pytest.raises(ValueError, match="backend must be one of reference, compiled"):
        ControllerConfig(backend="fortran")


def test_the_compiled_state_read_is_the_reference_read(walking):
    """Feet and Jacobians to 1e-12 (closed form against pinocchio's tree); the base pose to
    1e-6: PyBullet's multiplyTransforms and getMatrixFromQuaternion, which the reference
    calls, round to single precision; gravity torques equal pinocchio's for the same pose."""
    session, fast = walking
    kin = session.robot.kin
    for _ in range(400):
        session.tick()
        ref = session.robot.read_state()
        got = fast.read_state()
        for name in ("q", "dq", "base_ang_vel", "tau"):
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
        for name in ("foot_pos_base", "foot_jacobians_base"):
            np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-12)
        for name in ("base_pos", "base_quat", "rot", "foot_pos", "base_lin_vel"):
            np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-6)
        assert got.stamp_s == ref.stamp_s
        np.testing.assert_allclose(fast._g_tau, kin.gravity_torques(got.q, got.base_quat), rtol=0, atol=1e-11)


def test_every_control_tick_computes_the_reference_terms(walking):
    """Each tick of a 3 s walk (turns, swing, late and early touchdowns), the compiled tick
    from the reference's own state and controller state gives the same gait modes and
    joint-law terms to 1e-9 relative (quadprog solves both QPs; their normal equations differ
    in the last bits)."""
    session, fast = walking
    ref = session.controller
    worst = dict.fromkeys(OUTPUTS, 0.0)
    for _ in range(750):  # control ticks
        s = session.robot.read_state()
        for name in CARRIED:
            setattr(fast, name, getattr(ref, name).copy())
        fast.yaw_des, fast._qp_count = ref.yaw_des, ref._qp_count
        fast._last_stance_l = list(ref._last_stance_l)
        fast.gait = copy.deepcopy(ref.gait)
        fast._g_tau = session.robot.kin.gravity_torques(s.q, s.base_quat)
        fast._control_tick(s)
        ref.state = s
        ref._control_tick(s)
        assert fast.gait.mode.tolist() == ref.gait.mode.tolist()
        assert fast.yaw_des == pytest.approx(ref.yaw_des, abs=1e-12)
        for name in OUTPUTS:
            worst[name] = max(worst[name], _rel(getattr(fast, name), getattr(ref, name)))
        tau_fast = K.joint_law(fast._tau_ff, fast._Kq, fast._Dq, fast._q_des, s.q, s.dq)
        # the reference's joint law at a control tick, then its second physics step
        ref._step_count += 1
        tau = ref._tau_ff - (ref._Dq @ s.dq.reshape(4, 3, 1))[:, :, 0]
        assert _rel(tau_fast, tau.reshape(12)) < 1e-9
        session.robot._command_torques(tau.reshape(12))
        session.robot.step_simulation()
        ref.step()
    assert not session.robot.is_fallen()
    assert max(worst.values()) < 1e-9, worst


def test_the_compiled_controller_walks_the_reference_walk():
    """A 4 s trot at 0.5 m/s with a turn: both controllers walk it; on flat ground the two
    walks stay within 1 mm of each other (rounding differences do not grow there)."""
    ends = {}
    for backend in ("reference", "compiled"):
        config = SessionConfig(camera=None, foot_sensor=None, controller=ControllerConfig(backend=backend))
        with Go2Session(None, config, world=build_flat_world(0.8)) as session:
            session.reset()
            session.set_command(0.5, 0.0, 0.2)
            for _ in range(1000):
                tick = session.tick()
                assert not tick.fallen
            ends[backend] = tick.state.base_pos.copy()
    assert np.linalg.norm(ends["reference"][:2]) > 1.5  # it walked
    np.testing.assert_allclose(ends["compiled"], ends["reference"], rtol=0, atol=1e-3)


def test_the_leg_model_refuses_a_chain_it_was_not_written_for():
    kin = Go2Kinematics()
    L.leg_model(kin)  # the Go2's
    placement = kin.model.jointPlacements[2]
    kin.model.jointPlacements[2] = pin.SE3(pin.utils.rotate("z", 0.1), placement.translation)
    with pytest.raises(ValueError, match="FL_thigh_joint"):
        L.leg_model(kin)
