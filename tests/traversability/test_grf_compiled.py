"""``GrfConfig.backend: compiled`` (the numba kernels of traversability/contacts/grf_kernels.py) gives
the reference's GRF estimate to rounding: on random samples with missing entries, on degenerate
support planes and singular Jacobians, in the realised-force option, and through the contact
tracker on a walk (the same contacts, the same indicators)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from envs.go2.kinematics import go2_urdf_path
from tests.traversability.test_grf_paths import _mapping
from traversability.contacts.grf import GrfConfig, estimate_grf, estimate_grf_like
from traversability.contacts.grf_realised import LegDynamicsGrf
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

RNG = np.random.default_rng(2212)
REF, COMPILED = GrfConfig(), GrfConfig(backend="compiled")
FIELDS = ("force_base", "force_odom", "normal_n", "tangential_odom", "kappa", "plane_normal_odom")


def _close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> bool:
    """Equal to rounding: the same NaN entries, the rest within ``rtol`` of the larger magnitude."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if not np.array_equal(np.isnan(a), np.isnan(b)):
        return False
    ok = ~np.isnan(a)
    scale = max(1.0, float(np.max(np.abs(a[ok]), initial=0.0)))
    return bool(np.all(np.abs(a[ok] - b[ok]) <= rtol * scale))


def _assert_same(ref, comp) -> None:
    assert ref.plane_fitted == comp.plane_fitted
    for name in FIELDS:
        assert _close(getattr(ref, name), getattr(comp, name)), name
    assert np.array_equal(ref.valid, comp.valid)


def test_backend_is_checked_by_name():
    with pytest.raises(ValueError, match="GrfConfig.backend must be one of"):
        GrfConfig(backend="fast")


@pytest.mark.parametrize("nan", [0.0, 0.2])
def test_random_samples_give_the_reference_estimate(nan):
    for _ in range(300):
        s = ProprioSample.from_mapping(_mapping(RNG, nan=nan))
        for stance in (RNG.random(4) < 0.7, np.ones(4, bool), None):
            _assert_same(estimate_grf(s, stance, REF), estimate_grf(s, stance, COMPILED))
        force = RNG.normal(0, 50, (4, 3))
        _assert_same(estimate_grf(s, None, REF, force_base=force), estimate_grf(s, None, COMPILED, force_base=force))


def test_degenerate_planes_and_missing_orientation_fall_back_alike():
    base = _mapping(RNG)
    flat = np.c_[RNG.normal(0, 0.2, (4, 2)), np.zeros(4)]
    cases = {
        "collinear": np.c_[np.linspace(-0.2, 0.2, 4), np.linspace(-0.1, 0.1, 4), np.zeros(4)],
        "steep": np.c_[flat[:, 0], flat[:, 1], 2.0 * flat[:, 0]],  # 63 degrees: above the 40 degree cap
        "flat": flat,
        "one_missing": np.where(np.arange(12).reshape(4, 3) == 4, np.nan, flat),
    }
    for name, feet in cases.items():
        s = ProprioSample.from_mapping({**base, "foot_pos_odom": feet})
        ref, comp = estimate_grf(s, np.ones(4, bool), REF), estimate_grf(s, np.ones(4, bool), COMPILED)
        _assert_same(ref, comp)
        assert ref.plane_fitted == (name in ("flat", "one_missing"))
    s = ProprioSample.from_mapping({**base, "base_quat_odom": np.array([np.nan, 0.0, 0.0, 1.0])})
    ref, comp = estimate_grf(s, None, REF), estimate_grf(s, None, COMPILED)
    _assert_same(ref, comp)
    assert np.isnan(comp.force_odom).all()


def test_a_singular_jacobian_without_damping_takes_the_pseudo_inverse():
    """A zero Jacobian makes J^T J exactly singular: the reference solves the whole stack by the
    pseudo-inverse, the kernel that leg alone (for a regular leg both equal the inverse to rounding).
    (A Jacobian singular only in exact arithmetic meets a tiny pivot instead, in both: an
    ill-posed solve whose digits neither backend owns, so it is not compared.)"""
    cfg_ref, cfg_comp = GrfConfig(damping_mu=0.0), GrfConfig(damping_mu=0.0, backend="compiled")
    for _ in range(50):
        data = _mapping(RNG)
        J = data["foot_jacobians_base"].copy()
        J[RNG.integers(4)] = 0.0
        s = ProprioSample.from_mapping({**data, "foot_jacobians_base": J})
        with np.errstate(invalid="ignore"):  # the reference's singular solve, before its fallback
            ref = estimate_grf(s, None, cfg_ref)
        _assert_same(ref, estimate_grf(s, None, cfg_comp))


def test_the_realised_force_option_and_its_split_agree():
    ref, comp = LegDynamicsGrf(go2_urdf_path()), LegDynamicsGrf(go2_urdf_path(), COMPILED)
    for i in range(200):
        data = _mapping(RNG, nan=0.1)
        data["stamp_s"] = 0.004 * (i + 1)
        s = ProprioSample.from_mapping(data)
        f_ref, f_comp = ref.force_base(s), comp.force_base(s)
        assert _close(f_ref, f_comp)
        like_ref, like_comp = estimate_grf(s, None, REF), estimate_grf(s, None, COMPILED)
        _assert_same(estimate_grf_like(s, like_ref, f_ref), estimate_grf_like(s, like_comp, f_comp, COMPILED))


def test_the_realised_force_kernel_follows_the_reference_through_missing_entries_and_stamps():
    """``grf_kernels.realised_state`` makes the reference's checks in its order: a missing
    quaternion, q or dq forgets the previous velocity; a missing base twist, a first sample, or a
    stamp not after the previous one gives no acceleration; a missing base position gives no force."""
    ref, comp = LegDynamicsGrf(go2_urdf_path()), LegDynamicsGrf(go2_urdf_path(), COMPILED)
    keys = ("base_quat_odom", "q", "dq", "base_lin_vel_odom", "base_ang_vel_odom", "base_pos_odom")
    stamp, seen = 0.0, set()
    for _ in range(600):
        data = _mapping(RNG)
        stamp += float(RNG.choice([0.004, 0.004, 0.004, 0.0, -0.002]))
        data["stamp_s"] = stamp
        if RNG.random() < 0.3:
            key = keys[RNG.integers(len(keys))]
            a = data[key].copy()
            a.reshape(-1)[RNG.integers(a.size)] = np.nan
            data[key] = a
            seen.add(key)
        s = ProprioSample.from_mapping(data)
        f_ref, f_comp = ref.force_base(s), comp.force_base(s)
        assert _close(f_ref, f_comp)
        assert (ref._prev is None) == (comp._prev is None)
        if ref._prev is not None:
            assert ref._prev[0] == comp._prev[0] and _close(ref._prev[1], comp._prev[1])
    assert seen == set(keys)


def test_the_compiled_tangential_norm_is_the_norm_of_its_tangential_force():
    for _ in range(300):
        s = ProprioSample.from_mapping(_mapping(RNG, nan=0.2))
        est = estimate_grf(s, RNG.random(4) < 0.7, COMPILED)
        t = est.tangential_odom
        assert np.array_equal(est.tangential_norm_n, np.linalg.norm(t, axis=-1), equal_nan=True)
        like = estimate_grf_like(s, est, RNG.normal(0, 50, (4, 3)), COMPILED)
        t = like.tangential_odom
        assert np.array_equal(like.tangential_norm_n, np.linalg.norm(t, axis=-1), equal_nan=True)
    # the norm is cached, so the force it stands for cannot change under it
    for arr in (est.tangential_odom, est.tangential_norm_n, like.tangential_odom):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0


def _walk_samples(ticks: int = 600) -> list[ProprioSample]:
    from envs.session import Go2Session, SessionConfig, proprio_mapping
    from envs.world.terrain import build_flat_world

    out = []
    with Go2Session(None, SessionConfig(camera=None), world=build_flat_world(0.6)) as session:
        session.reset()
        session.set_command(0.5, 0.0, 0.2)
        for _ in range(ticks):
            tick = session.tick(want_frame=False)
            out.append(ProprioSample.from_mapping(proprio_mapping(tick.state, tick.foot_force)))
    return out


@pytest.mark.parametrize("estimator", ["torque", "realised"])
def test_the_tracker_finds_the_same_contacts_with_the_same_indicators(estimator):
    samples = _walk_samples()
    results = []
    for grf in (REF, COMPILED):
        cfg = ContactTrackerConfig(grf=grf, grf_estimator=estimator, contact_source="torque")
        tracker = ContactTracker(cfg, realised_grf=LegDynamicsGrf(go2_urdf_path(), grf))
        results.append([o for s in samples for o in tracker.update(s)])
    ref, comp = results
    assert len(ref) > 10 and len(ref) == len(comp)
    for a, b in zip(ref, comp):
        assert (a.foot, a.touchdown_s, a.liftoff_s, a.n_samples, a.rejected) == (
            b.foot,
            b.touchdown_s,
            b.liftoff_s,
            b.n_samples,
            b.rejected,
        )
        for f in dataclasses.fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if isinstance(x, (float, np.ndarray)):
                assert _close(x, y, rtol=1e-7), f.name


_FRESH_PROCESS = """
from envs.go2.kinematics import go2_urdf_path
from tests.traversability.contact_streams import one_foot_stream, trapezoid_n
from traversability.contacts import grf_kernels
from traversability.contacts.grf import GrfConfig
from traversability.contacts.grf_realised import LegDynamicsGrf
from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

grf = GrfConfig(backend="compiled")
kernels = (grf_kernels.estimate, grf_kernels.split, grf_kernels.damped_grf, grf_kernels.realised_state)
for source in ("sensor", "torque"):
    tracker = ContactTracker(ContactTrackerConfig(grf=grf, contact_source=source), realised_grf=LegDynamicsGrf(go2_urdf_path(), grf))
    assert tracker.kernel_load_ms > 0.0
    before = [len(k.signatures) for k in kernels]
    flags = (lambda t: 0.1 <= t <= 0.3) if source == "sensor" else None
    for s in one_foot_stream(trapezoid_n, flags_of_t=flags):
        tracker.update(s)
    assert [len(k.signatures) for k in kernels] == before, source
print("ok")
"""


def test_the_kernels_load_when_the_tracker_is_built_not_in_its_first_samples():
    """A compiled tracker compiles or loads its kernels at construction (``kernel_load_ms``) for the
    argument types its samples bring, so no sample pays for compiling (the walk and closed-loop
    benchmarks time the samples). In a fresh interpreter, so that no earlier test's calls have
    compiled those types already."""
    import subprocess
    import sys
    from pathlib import Path

    assert ContactTracker(ContactTrackerConfig()).kernel_load_ms == 0.0
    root = Path(__file__).resolve().parents[2]
    run = subprocess.run([sys.executable, "-c", _FRESH_PROCESS], cwd=root, capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]
