"""Issue 22, fourth round: the tracker's leaner GRF paths equal the formulations they replaced.

Each check compares, bit for bit (``np.array_equal``), on seeded random inputs with missing
(NaN) entries, the sample-level path the tracker takes (cached finiteness, no re-checks,
conditioning on floats, the plane's mean as sum / count) with the public, checked
functions or with the numpy expression used before.
"""

from __future__ import annotations

import numpy as np
import pytest

from envs.go2.kinematics import go2_urdf_path
from tests.envs.test_tick_paths import _sample
from traversability.contacts.grf import (
    GrfConfig,
    damped_grf_base,
    estimate_grf,
    jacobian_conditioning,
    support_plane_normal,
)
from traversability.contacts.grf_realised import LegDynamicsGrf
from traversability.contacts.proprio import ProprioSample

RNG = np.random.default_rng(2204)


def _mapping(rng: np.random.Generator, nan: float = 0.0) -> dict:
    """A random sample's fields (``test_tick_paths``' sample), feet near a plane, some entries NaN."""
    data = {k: v for k, v in _sample(rng).to_mapping().items() if v is not None}
    data["stamp_s"] = float(rng.uniform(0, 10))
    data["foot_pos_odom"] = rng.normal(0, 0.3, (4, 3)) * np.array([1.0, 1.0, float(rng.choice([0.0, 0.1, 1.0]))])
    for key in ("tau", "foot_pos_odom", "foot_jacobians_base", "q", "base_pos_odom"):
        if rng.random() < nan:
            a = data[key].copy()
            a.reshape(-1)[rng.integers(a.size)] = np.nan
            data[key] = a
    return data


def _plane_before(pos: np.ndarray, stance: np.ndarray, config: GrfConfig) -> tuple[np.ndarray, bool]:
    """support_plane_normal as it was written before (mean, np.sqrt, np.cos)."""
    pts = pos[stance & np.all(np.isfinite(pos), axis=1)]
    if len(pts) < 3:
        return np.array([0.0, 0.0, 1.0]), False
    _, s, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=True)
    if s[1] / np.sqrt(len(pts)) < max(config.plane_min_spread_m, 1e-12):
        return np.array([0.0, 0.0, 1.0]), False
    normal = vt[2] / np.linalg.norm(vt[2])
    if normal[2] < 0:
        normal = -normal
    if normal[2] < np.cos(config.plane_max_tilt_rad):
        return np.array([0.0, 0.0, 1.0]), False
    return normal, True


def test_conditioning_on_floats_equals_numpy_divide():
    for _ in range(300):
        J = RNG.normal(size=(4, 3, 3)) * RNG.choice([1e-6, 1.0, 1e3])
        J[RNG.integers(4)] *= float(RNG.random() < 0.2)  # a zero Jacobian: sigma_max 0 gives 0
        sv = np.linalg.svd(J, compute_uv=False)
        ref = np.divide(sv[:, -1], sv[:, 0], out=np.zeros(4), where=sv[:, 0] > 0)
        assert np.array_equal(jacobian_conditioning(J), ref)
    one = RNG.normal(size=(3, 3))  # a single Jacobian keeps the array path
    sv = np.linalg.svd(one, compute_uv=False)
    assert jacobian_conditioning(one) == sv[-1] / sv[0]


@pytest.mark.parametrize("config", [GrfConfig(), GrfConfig(plane_min_spread_m=0.0, plane_max_tilt_rad=0.3)])
def test_support_plane_equals_the_mean_based_fit(config):
    for _ in range(400):
        pos = RNG.normal(0, 0.3, (4, 3)) * np.array([1.0, 1.0, RNG.choice([0.0, 0.05, 1.0])])
        if RNG.random() < 0.2:
            pos[RNG.integers(4), RNG.integers(3)] = np.nan
        if RNG.random() < 0.1:
            pos[:, 1] = 0.5 * pos[:, 0]  # collinear in the plane
        stance = RNG.random(4) < 0.8
        normal, fitted = support_plane_normal(pos, stance, config)
        ref_normal, ref_fitted = _plane_before(pos, stance, config)
        assert fitted == ref_fitted and np.array_equal(normal, ref_normal)


def test_sample_grf_equals_the_checked_public_functions():
    realised, reference = LegDynamicsGrf(go2_urdf_path()), LegDynamicsGrf(go2_urdf_path())
    for i in range(300):
        data = _mapping(RNG, nan=0.15)
        data["stamp_s"] = 0.004 * (i + 1)
        s = ProprioSample.from_mapping(data)
        stance = RNG.random(4) < 0.7
        est = estimate_grf(s, stance)
        J, tau = s.foot_jacobians_base, s.tau.reshape(4, 3)
        force = damped_grf_base(J, tau)
        assert np.array_equal(est.force_base, force, equal_nan=True)
        assert np.array_equal(est.kappa, jacobian_conditioning(J), equal_nan=True)
        normal, fitted = support_plane_normal(s.foot_pos_odom, stance)
        assert est.plane_fitted == fitted and np.array_equal(est.plane_normal_odom, normal)
        force_odom = force @ s.base_rot_odom().T
        assert np.array_equal(est.force_odom, force_odom, equal_nan=True)
        assert np.array_equal(est.valid, np.all(np.isfinite(force_odom), axis=1))
        # the realised-force option, against its steps written with the public checked functions
        f_real = realised.force_base(s)
        ref = _realised_before(reference, s)
        assert np.array_equal(f_real, ref, equal_nan=True)


def _realised_before(grf: LegDynamicsGrf, sample: ProprioSample) -> np.ndarray:
    """LegDynamicsGrf.force_base as it was: every array checked for finiteness, then damped_grf_base."""
    import pinocchio as pin

    quat = sample.base_quat_odom
    if not (np.isfinite(quat).all() and np.isfinite(sample.q).all() and np.isfinite(sample.dq).all()):
        grf._prev = None
        return np.full((4, 3), np.nan)
    R = sample.base_rot_odom()
    v = np.concatenate([R.T @ sample.base_lin_vel_odom, R.T @ sample.base_ang_vel_odom, sample.dq])
    prev, grf._prev = grf._prev, (sample.stamp_s, v)
    if prev is None or not np.isfinite(v).all() or sample.stamp_s <= prev[0]:
        return np.full((4, 3), np.nan)
    a = (v - prev[1]) / (sample.stamp_s - prev[0])
    q = np.concatenate([sample.base_pos_odom, quat / np.linalg.norm(quat), sample.q])
    if not np.isfinite(q).all():
        return np.full((4, 3), np.nan)
    dyn = np.asarray(pin.rnea(grf.model, grf.data, q, v, a))[6:]
    return damped_grf_base(sample.foot_jacobians_base, (sample.tau - dyn).reshape(4, 3))


def test_from_mapping_equals_the_constructor_and_checks_alike():
    for _ in range(50):
        data = _mapping(RNG, nan=0.3)
        force = RNG.normal(size=4)
        force[0] = np.nan if RNG.random() < 0.3 else force[0]  # finite() of a field beside the state arrays
        data.update(contact_flags=RNG.random(4) < 0.5, foot_force=force, foot_force_stamp_s=0.0)
        a, b = ProprioSample.from_mapping(data), ProprioSample(**data)
        for name in ProprioSample.field_names():
            x, y = getattr(a, name), getattr(b, name)
            if isinstance(x, np.ndarray):
                assert np.array_equal(x, y, equal_nan=True) and x.dtype == y.dtype and not x.flags.writeable
                assert x is not data[name]
            else:
                assert x == y
            if isinstance(x, np.ndarray) and x.dtype == np.float64:  # every array field, foot_force too
                assert a.finite(name) == bool(np.isfinite(x).all())
    bare = {k: v for k, v in _mapping(RNG).items()}
    s = ProprioSample.from_mapping(bare)
    assert s.contact_flags is None and s.foot_force is None and s.foot_force_stamp_s is None
    with pytest.raises(ValueError, match="missing key"):
        ProprioSample.from_mapping({k: v for k, v in bare.items() if k != "tau"})
    with pytest.raises(ValueError, match="non-zero quaternion"):
        ProprioSample.from_mapping({**bare, "base_quat_odom": np.zeros(4)})
    with pytest.raises(ValueError, match="foot_force_stamp_s"):
        ProprioSample.from_mapping({**bare, "foot_force_stamp_s": bare["stamp_s"] + 1.0})
    nan_quat = ProprioSample.from_mapping({**bare, "base_quat_odom": np.array([np.nan, 0, 0, 1.0])})
    assert not nan_quat.finite("base_quat_odom")  # a missing orientation is allowed (NaN), as before
