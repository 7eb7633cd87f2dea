"""Go2Kinematics: IK inverts FK, Jacobians match finite differences, gravity statics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from envs.go2.kinematics import JOINT_NAMES, LEG_NAMES, Go2Kinematics, nominal_q

KIN = Go2Kinematics()


def test_names_and_mass():
    assert LEG_NAMES == ("FL", "FR", "RL", "RR")
    assert len(JOINT_NAMES) == 12 and JOINT_NAMES[4] == "FR_thigh_joint"
    assert KIN.total_mass == pytest.approx(15.017, abs=0.01)


def test_nominal_feet_symmetric():
    feet = KIN.foot_positions_base(nominal_q())
    assert feet.shape == (4, 3)
    assert np.allclose(feet[0, [0, 2]], feet[1, [0, 2]])
    assert feet[0, 1] == pytest.approx(-feet[1, 1])
    assert np.all(feet[:, 2] < -0.25)


@settings(max_examples=60, deadline=None)
@given(leg=st.integers(0, 3), hip=st.floats(-0.6, 0.6), thigh=st.floats(0.0, 1.6), calf=st.floats(-2.5, -0.9))
def test_ik_inverts_fk(leg, hip, thigh, calf):
    q = nominal_q()
    q[3 * leg : 3 * leg + 3] = (hip, thigh, calf)
    target = KIN.foot_positions_base(q)[leg]
    q_ik = KIN.leg_ik(leg, target)
    q2 = q.copy()
    q2[3 * leg : 3 * leg + 3] = q_ik
    assert np.allclose(KIN.foot_positions_base(q2)[leg], target, atol=1e-6)


def test_jacobian_matches_finite_differences():
    rng = np.random.default_rng(0)
    q = nominal_q() + rng.uniform(-0.3, 0.3, 12)
    J = KIN.foot_jacobians_base(q)
    p0 = KIN.foot_positions_base(q)
    eps = 1e-6
    for j in range(12):
        dq = np.zeros(12)
        dq[j] = eps
        d = (KIN.foot_positions_base(q + dq) - p0) / eps
        leg, col = divmod(j, 3)
        assert np.allclose(d[leg], J[leg][:, col], atol=1e-5)
        others = [i for i in range(4) if i != leg]
        assert np.allclose(d[others], 0.0, atol=1e-9)


def test_gravity_torques_are_the_gradient_of_potential_energy():
    """g(q) = dV/dq with V the legs' potential energy for gravity seen in the base frame."""
    rng = np.random.default_rng(1)
    q = nominal_q() + rng.uniform(-0.3, 0.3, 12)
    quat = np.array([0.1, -0.2, 0.3, 0.9])
    quat /= np.linalg.norm(quat)
    g = KIN.gravity_torques(q, quat)
    R = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).toRotationMatrix()
    g_base = R.T @ np.array([0.0, 0.0, -9.81])

    def potential(qq):
        pin.forwardKinematics(KIN.model, KIN.data, qq)
        v = 0.0
        for j in range(1, KIN.model.njoints):
            inertia = KIN.model.inertias[j]
            com = KIN.data.oMi[j].act(inertia.lever)
            v -= inertia.mass * float(g_base @ com)
        return v

    eps = 1e-6
    fd = np.array(
        [(potential(q + eps * np.eye(12)[i]) - potential(q - eps * np.eye(12)[i])) / (2 * eps) for i in range(12)]
    )
    assert np.allclose(g, fd, atol=1e-5)
    # symmetric legs upright: left/right hip torques opposite, thigh/calf equal
    g0 = KIN.gravity_torques(nominal_q(), np.array([0, 0, 0, 1.0]))
    assert g0[0] == pytest.approx(-g0[3], abs=1e-9) and g0[1] == pytest.approx(g0[4], abs=1e-9)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="shape"):
        KIN.foot_positions_base(np.zeros(11))
    with pytest.raises(ValueError, match="leg"):
        KIN.leg_ik(7, np.zeros(3))


def test_a_non_finite_state_is_fallen():
    """NaN compares False with every bound: such a base was 'upright' before."""
    from types import SimpleNamespace

    from envs.go2.robot import Go2Robot

    ground = SimpleNamespace(ground_height=lambda x, y: 0.0)
    upright = SimpleNamespace(rot=np.eye(3), base_pos=np.array([0.0, 0.0, 0.3]))
    assert not Go2Robot.is_fallen(ground, upright)
    assert Go2Robot.is_fallen(ground, SimpleNamespace(rot=np.eye(3), base_pos=np.array([0.0, 0.0, np.nan])))
    assert Go2Robot.is_fallen(ground, SimpleNamespace(rot=np.full((3, 3), np.nan), base_pos=upright.base_pos))
