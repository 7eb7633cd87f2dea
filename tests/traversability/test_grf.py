"""GRF estimation (Eq. paper_damped_grf), support plane and ProprioSample, on synthetic data."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from traversability.contacts.grf import (
    GrfConfig,
    damped_grf_base,
    estimate_grf,
    jacobian_conditioning,
    quat_xyzw_to_matrix,
    support_plane_normal,
)
from traversability.contacts.proprio import JOINT_NAMES, ProprioSample

# a Go2-like leg Jacobian (m/rad): hip abduction, thigh and calf pitch, leg bent
J_LEG = np.array([[0.0, -0.19, -0.10], [0.32, 0.0, 0.0], [0.03, 0.05, 0.17]])


def quat_axis_angle(axis, angle) -> np.ndarray:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.r_[axis * np.sin(angle / 2), np.cos(angle / 2)]


def make_sample(force_odom=None, quat=(0, 0, 0, 1), foot_pos=None, J=None, flags=None, stamp=0.0):
    """A sample whose torques are those that hold ``force_odom`` (4, 3): tau = -J^T R^T F."""
    J = np.repeat(J_LEG[None], 4, axis=0) if J is None else np.asarray(J, float)
    R = quat_xyzw_to_matrix(np.asarray(quat, float))
    F = np.zeros((4, 3)) if force_odom is None else np.asarray(force_odom, float)
    f_base = F @ R  # rows: R^T f
    tau = -np.einsum("lij,li->lj", J, f_base).reshape(12)
    if foot_pos is None:
        foot_pos = np.array([[0.19, 0.14, 0.0], [0.19, -0.14, 0.0], [-0.19, 0.14, 0.0], [-0.19, -0.14, 0.0]])
    return ProprioSample(
        stamp_s=stamp,
        q=np.zeros(12),
        dq=np.zeros(12),
        tau=tau,
        base_pos_odom=[0, 0, 0.3],
        base_quat_odom=quat,
        base_lin_vel_odom=[0.3, 0, 0],
        base_ang_vel_odom=np.zeros(3),
        foot_pos_odom=foot_pos,
        foot_jacobians_base=J,
        contact_flags=flags,
    )


# ---------------------------------------------------------------- damped inverse


def test_known_jacobian_and_torque_give_back_the_force():
    F = np.array([5.0, -3.0, 70.0])
    tau = -J_LEG.T @ F
    est = damped_grf_base(J_LEG, tau, 1e-3)
    # damping bias ~ (mu / sigma_min)^2 |F| = 9e-5 |F| for this leg
    np.testing.assert_allclose(est, F, atol=2e-4 * np.linalg.norm(F))
    assert not np.allclose(damped_grf_base(J_LEG, tau, 0.05), F, atol=1.0)  # heavy damping shows


def test_sign_convention_ground_pushing_up_gives_positive_normal():
    s = make_sample(force_odom=np.tile([0.0, 0.0, 60.0], (4, 1)))
    est = estimate_grf(s)
    np.testing.assert_allclose(est.normal_n, 60.0, rtol=1e-4)
    # the torques themselves are the negated transpose map: flipping them flips the force
    flipped = ProprioSample.from_mapping({**s.to_mapping(), "tau": -s.tau})
    assert np.all(estimate_grf(flipped).normal_n < -59.0)


def test_damping_keeps_a_singular_leg_finite():
    J = J_LEG.copy()
    J[:, 2] = J[:, 1]  # rank 2: a stretched leg
    tau = np.array([1.0, -2.0, 3.0])
    F = damped_grf_base(J, tau, 1e-3)
    assert np.all(np.isfinite(F))
    assert jacobian_conditioning(J) < 1e-9
    # in the range of J the estimate still reproduces a force that J can hold
    F_true = np.array([0.0, 0.0, 50.0])
    F_est = damped_grf_base(J, -J.T @ F_true, 1e-3)
    np.testing.assert_allclose(-J.T @ F_est, -J.T @ F_true, rtol=1e-3, atol=1e-3)


def test_damping_biases_the_force_as_mu_squared():
    J = 0.05 * np.eye(3)  # sigma = 0.05: relative bias mu^2 / sigma^2 = 4e-4 at mu = 1e-3
    F = np.array([0.0, 0.0, 100.0])
    est = damped_grf_base(J, -J.T @ F, 1e-3)
    np.testing.assert_allclose(est[2], 100.0 / (1 + 1e-6 / 0.05**2), rtol=1e-9)
    np.testing.assert_allclose(damped_grf_base(J, -J.T @ F, 0.0), F, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-0.4, 0.4), min_size=9, max_size=9), st.lists(st.floats(-200, 200), min_size=3, max_size=3))
def test_damped_inverse_recovers_force_for_well_conditioned_legs(jflat, force):
    J = np.array(jflat).reshape(3, 3) + 0.2 * np.eye(3)
    s = np.linalg.svd(J, compute_uv=False)
    assume(s[-1] >= 0.05)
    F = np.array(force)
    est = damped_grf_base(J, -J.T @ F, 1e-3)
    np.testing.assert_allclose(est, F, atol=1e-3 * (1 + np.linalg.norm(F)))


def test_missing_torque_or_jacobian_gives_nan_and_invalid():
    s = make_sample(force_odom=np.tile([0.0, 0.0, 40.0], (4, 1)))
    m = s.to_mapping()
    tau = s.tau.copy()
    tau[4] = np.nan  # FR thigh
    J = s.foot_jacobians_base.copy()
    J[3, 0, 0] = np.nan  # RR
    est = estimate_grf(ProprioSample.from_mapping({**m, "tau": tau, "foot_jacobians_base": J}))
    assert est.valid.tolist() == [True, False, True, False]
    assert np.isnan(est.normal_n[1]) and np.isnan(est.kappa[3]) and np.isfinite(est.kappa[1])
    np.testing.assert_allclose(est.normal_n[[0, 2]], 40.0, rtol=1e-4)


def test_jacobian_conditioning_ratio():
    np.testing.assert_allclose(jacobian_conditioning(np.diag([1.0, 2.0, 4.0])), 0.25)
    np.testing.assert_allclose(jacobian_conditioning(np.zeros((3, 3))), 0.0)
    k = jacobian_conditioning(np.stack([np.eye(3), np.diag([0.1, 1.0, 1.0])]))
    np.testing.assert_allclose(k, [1.0, 0.1])


# ---------------------------------------------------------------- rotation to odom


def test_quaternion_matrix_matches_known_rotations():
    np.testing.assert_allclose(
        quat_xyzw_to_matrix(quat_axis_angle([0, 0, 1], np.pi / 2)), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12
    )
    R = quat_xyzw_to_matrix(2.0 * quat_axis_angle([1, 1, 0], 0.7))  # not unit: normalised
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    with pytest.raises(ValueError, match="non-zero"):
        quat_xyzw_to_matrix(np.zeros(4))


def test_force_is_rotated_from_base_to_odom():
    quat = quat_axis_angle([0.3, 1.0, 0.2], 0.4)
    F = np.array([[10.0, -4.0, 55.0]] * 4)
    est = estimate_grf(make_sample(force_odom=F, quat=quat))
    np.testing.assert_allclose(est.force_odom, F, atol=0.02)
    R = quat_xyzw_to_matrix(quat)
    np.testing.assert_allclose(est.force_base, F @ R, atol=0.02)
    assert not np.allclose(est.force_base, F, atol=1.0)  # the rotation did matter


# ---------------------------------------------------------------- support plane

TILT = np.arctan(0.2)


def feet_on_plane(slope_x=0.2, slope_y=0.0, offset=0.05):
    xy = np.array([[0.2, 0.15], [0.2, -0.15], [-0.2, 0.15], [-0.2, -0.15]])
    return np.c_[xy, offset + slope_x * xy[:, 0] + slope_y * xy[:, 1]]


def test_support_plane_from_three_feet():
    n, fitted = support_plane_normal(feet_on_plane(), np.array([True, True, False, True]))
    assert fitted
    np.testing.assert_allclose(n, np.array([-0.2, 0.0, 1.0]) / np.hypot(0.2, 1.0), atol=1e-12)


def test_support_plane_from_four_feet_is_least_squares_and_points_up():
    pos = feet_on_plane(slope_x=-0.1, slope_y=0.15)
    n, fitted = support_plane_normal(pos[::-1], np.ones(4, bool))  # order does not matter
    assert fitted and n[2] > 0
    np.testing.assert_allclose(n, np.array([0.1, -0.15, 1.0]) / np.linalg.norm([0.1, -0.15, 1.0]), atol=1e-9)
    # four non-coplanar feet: the normal minimises the summed squared orthogonal distances
    pos[0, 2] += 0.02
    pos[3, 2] += 0.01
    n, fitted = support_plane_normal(pos, np.ones(4, bool))
    assert fitted

    def residual(normal):
        normal = normal / np.linalg.norm(normal)
        return np.sum(((pos - pos.mean(axis=0)) @ normal) ** 2)

    rng = np.random.default_rng(0)
    others = n + 0.02 * rng.standard_normal((200, 3))
    assert residual(n) <= min(residual(o) for o in others)


@pytest.mark.parametrize("stance", [None, [True, True, False, False], [False] * 4])
def test_support_plane_is_horizontal_with_fewer_than_three_feet(stance):
    n, fitted = support_plane_normal(feet_on_plane(), None if stance is None else np.array(stance))
    assert not fitted
    np.testing.assert_array_equal(n, [0.0, 0.0, 1.0])


def test_support_plane_degenerate_cases_fall_back_to_horizontal():
    collinear = np.array([[0.0, 0.0, 0.0], [0.1, 0.1, 0.05], [0.2, 0.2, 0.1], [0.3, 0.3, 0.15]])
    assert support_plane_normal(collinear, np.ones(4, bool)) == (pytest.approx([0, 0, 1]), False)
    wall = np.array([[0.3, -0.1, 0.0], [0.3, 0.1, 0.0], [0.3, 0.0, 0.3], [0.3, 0.1, 0.2]])
    assert not support_plane_normal(wall, np.ones(4, bool))[1]
    steep = feet_on_plane(slope_x=1.5)  # 56 degrees > the 40 degree default
    assert not support_plane_normal(steep, np.ones(4, bool))[1]
    assert support_plane_normal(steep, np.ones(4, bool), GrfConfig(plane_max_tilt_rad=1.2))[1]
    with_nan = feet_on_plane()
    with_nan[1] = np.nan  # only 3 finite feet remain: still a plane
    assert support_plane_normal(with_nan, np.ones(4, bool))[1]
    with_nan[2] = np.nan
    assert not support_plane_normal(with_nan, np.ones(4, bool))[1]


def test_normal_and_tangential_split_on_tilted_support_plane():
    F = np.array([[0.0, 0.0, 100.0]] * 4)  # vertical ground force, feet on a 0.2 slope
    est = estimate_grf(make_sample(force_odom=F, foot_pos=feet_on_plane()), stance=np.ones(4, bool))
    assert est.plane_fitted
    np.testing.assert_allclose(est.normal_n, 100.0 * np.cos(TILT), rtol=1e-4)
    np.testing.assert_allclose(est.tangential_norm_n, 100.0 * np.sin(TILT), atol=0.02)
    np.testing.assert_allclose(est.tangential_odom @ est.plane_normal_odom, 0.0, atol=1e-9)
    np.testing.assert_allclose(
        est.normal_n[:, None] * est.plane_normal_odom + est.tangential_odom, est.force_odom, atol=1e-9
    )
    # stance from the sample's contact flags when no stance is passed
    flagged = make_sample(force_odom=F, foot_pos=feet_on_plane(), flags=[True, True, True, False])
    assert estimate_grf(flagged).plane_fitted
    assert not estimate_grf(make_sample(force_odom=F, foot_pos=feet_on_plane())).plane_fitted


# ---------------------------------------------------------------- ProprioSample and config


def test_proprio_sample_checks_shapes_by_field_name():
    m = make_sample().to_mapping()
    with pytest.raises(ValueError, match=r"foot_jacobians_base must have shape \(4, 3, 3\)"):
        ProprioSample.from_mapping({**m, "foot_jacobians_base": np.zeros((4, 3))})
    with pytest.raises(ValueError, match="tau"):
        ProprioSample.from_mapping({**m, "tau": np.zeros(11)})
    with pytest.raises(ValueError, match="contact_flags"):
        ProprioSample.from_mapping({**m, "contact_flags": [True, False]})
    with pytest.raises(ValueError, match="stamp_s"):
        ProprioSample.from_mapping({**m, "stamp_s": float("nan")})
    with pytest.raises(ValueError, match="base_quat_odom"):
        ProprioSample.from_mapping({**m, "base_quat_odom": np.zeros(4)})


def test_proprio_sample_from_mapping_refuses_unknown_and_missing_keys():
    m = make_sample().to_mapping()
    with pytest.raises(ValueError, match="foot_forces"):
        ProprioSample.from_mapping({**m, "foot_forces": np.zeros((4, 3))})
    del m["dq"]
    with pytest.raises(ValueError, match="dq"):
        ProprioSample.from_mapping(m)
    m = make_sample().to_mapping()
    del m["contact_flags"]  # optional
    s = ProprioSample.from_mapping({**m, "q": list(range(12))})
    assert s.contact_flags is None and s.q.dtype == np.float64 and not s.q.flags.writeable
    flags = ProprioSample.from_mapping({**m, "contact_flags": [1, 0, 0, 1]}).contact_flags
    assert flags.dtype == bool and flags.tolist() == [True, False, False, True]
    assert len(JOINT_NAMES) == 12 and JOINT_NAMES[4] == "FR_thigh"


def test_grf_config_from_dict_refuses_unknown_keys():
    assert GrfConfig.from_dict({"damping_mu": 0.01}).damping_mu == 0.01
    with pytest.raises(ValueError, match="dampnig_mu"):
        GrfConfig.from_dict({"dampnig_mu": 0.01})
    with pytest.raises(ValueError, match="damping_mu"):
        GrfConfig(damping_mu=-1.0)
