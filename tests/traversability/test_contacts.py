"""ContactTracker on synthetic gaits (Sec. III-B); the indicators and confidences: test_contact_indicators."""

from __future__ import annotations

import numpy as np
import pytest

from tests.traversability.contact_streams import (
    DT,
    FEET_XY,
    FORCE_ONLY,
    J_LEG,
    G,
    one_foot_stream,
    run,
    sample_at,
    trapezoid_n,
)
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import (
    GO2_MASS_KG,
    ContactTracker,
    ContactTrackerConfig,
)

# ---------------------------------------------------------------- tracker on synthetic gaits


def test_hysteresis_contact_gives_the_expected_outcome():
    samples = one_foot_stream(trapezoid_n)
    t = np.array([s.stamp_s for s in samples])
    fn = trapezoid_n(t)
    i_td = int(np.argmax(fn > 20.0))
    i_lo = i_td + int(np.argmax(fn[i_td:] < 10.0))
    got = run(ContactTracker(FORCE_ONLY), samples)
    assert len(got) == 1
    emitted_at, o = got[0]
    assert emitted_at == pytest.approx(t[i_lo]) and o.liftoff_s == pytest.approx(t[i_lo])
    assert o.touchdown_s == pytest.approx(t[i_td])
    assert o.foot == 0 and o.foot_name == "FL"
    np.testing.assert_allclose(o.touchdown_pos_odom, [0.19 + 0.05 * t[i_td], 0.14, 0.0], atol=1e-12)
    stance = slice(i_td, i_lo + 1)
    n = i_lo - i_td + 1
    assert o.n_samples == o.n_force_samples == n
    assert o.planar_slip_m == pytest.approx(0.05 * (t[i_lo] - t[i_td]), abs=1e-12)
    fn_mean = fn[stance].mean()
    assert o.mean_normal_grf_n == pytest.approx(fn_mean, rel=1e-3)
    assert o.traction_index == pytest.approx(0.3 * fn_mean / (fn_mean + 1.0), rel=1e-3)
    # CoT: dq = 1 rad/s on every joint, so P_abs = sum |tau|
    tau_abs = np.array([np.abs(s.tau).sum() for s in samples[stance]])
    assert o.cost_of_transport == pytest.approx(tau_abs.mean() / (GO2_MASS_KG * G * 0.3), rel=1e-9)
    # loading window [t_td, t_td + 50 ms] holds 26 samples at 2 ms, on the 4000 N/s ramp and beyond
    win = (t >= t[i_td]) & (t <= t[i_td] + 0.05 + 1e-9)
    assert o.n_touchdown_samples == int(win.sum()) == 26
    a, b = np.flatnonzero(win)[[0, -1]]
    assert o.loading_rate_n_per_s == pytest.approx((fn[b] - fn[a]) / (t[b] - t[a]), rel=1e-3)
    np.testing.assert_allclose(o.c, 1.0)
    assert not o.rejected


def test_hysteresis_band_does_not_chatter_but_a_real_unload_splits_the_contact():
    def dip_to(level):
        return lambda t: level if 0.18 <= t < 0.2 else trapezoid_n(t)

    assert len(run(ContactTracker(FORCE_ONLY), one_foot_stream(dip_to(15.0)))) == 1  # in the 10-20 N band
    two = run(ContactTracker(FORCE_ONLY), one_foot_stream(dip_to(5.0)))
    assert len(two) == 2
    assert two[0][1].liftoff_s == pytest.approx(0.18) and two[1][1].touchdown_s == pytest.approx(0.2)
    narrow = ContactTrackerConfig(touchdown_force_n=14.0, liftoff_force_n=13.0, contact_height_band_m=0.0)
    assert len(run(ContactTracker(narrow), one_foot_stream(dip_to(12.0)))) == 2


def test_stillness_gate_accepts_a_light_touch_and_holds_it_until_the_foot_moves():
    # FL: swings (moving, 0 N), sets down lightly (still, 5 N), is loaded, unloads, stays
    # still for a while at 0 N, then moves away
    phases = [
        (0.00, 0.10, 0.0, True),
        (0.10, 0.14, 5.0, False),
        (0.14, 0.30, 80.0, False),
        (0.30, 0.34, 0.0, False),
        (0.34, 0.40, 0.0, True),
    ]
    samples = []
    for t in np.arange(0.0, 0.40, DT):
        fn, moving = next((f, m) for a, b, f, m in phases if a - 1e-9 <= t < b - 1e-9)
        F = np.zeros((4, 3))
        F[0, 2] = fn
        samples.append(sample_at(t, F, dq=1.0 if moving else 0.0, vel=(0.0, 0.0, 0.0)))
    ((emitted, o),) = run(ContactTracker(), samples)
    assert o.touchdown_s == pytest.approx(0.10) and o.liftoff_s == pytest.approx(0.34)
    assert o.n_samples == 121
    # without the gate: force hysteresis only, touchdown at the 20 N load, liftoff at unloading
    ((_, o),) = run(ContactTracker(FORCE_ONLY), samples)
    assert o.touchdown_s == pytest.approx(0.14) and o.liftoff_s == pytest.approx(0.30)
    # a still foot in the air (0 N) never touches down; a light load on a moving foot does not either
    idle = [sample_at(t, np.zeros((4, 3)), dq=0.0, vel=(0.0, 0.0, 0.0)) for t in DT * np.arange(50)]
    assert run(ContactTracker(), idle) == []
    light = np.zeros((4, 3))
    light[:, 2] = 8.0
    tracker = ContactTracker()
    run(tracker, [sample_at(t, light, dq=1.0) for t in DT * np.arange(50)])
    assert not tracker.in_stance.any()


def test_height_cue_accepts_a_sliding_light_landing_but_not_a_high_swing():
    # FL stands (dropped: no observed touchdown), swings high with +8 N of leg dynamics,
    # lands sliding with 5 N at its old stance height, is loaded, unloads still, moves away
    phases = [
        (0.00, 0.10, 80.0, False, 0.0),
        (0.10, 0.20, 8.0, True, 0.08),
        (0.20, 0.24, 5.0, True, 0.005),
        (0.24, 0.30, 80.0, False, 0.0),
        (0.30, 0.34, 0.0, False, 0.0),
        (0.34, 0.40, 0.0, True, 0.05),
    ]
    samples = []
    for t in np.arange(0.0, 0.40, DT):
        fn, moving, z = next((f, m, zz) for a, b, f, m, zz in phases if a - 1e-9 <= t < b - 1e-9)
        F = np.zeros((4, 3))
        F[0, 2] = fn
        pos = np.c_[FEET_XY, np.zeros(4)]
        pos[0, 2] = z
        samples.append(sample_at(t, F, pos, dq=1.0 if moving else 0.0, vel=(0.0, 0.0, 0.0)))
    ((_, o),) = run(ContactTracker(), samples)
    assert o.touchdown_s == pytest.approx(0.20) and o.liftoff_s == pytest.approx(0.34)
    ((_, o),) = run(ContactTracker(ContactTrackerConfig(contact_height_band_m=0.0)), samples)
    assert o.touchdown_s == pytest.approx(0.24)  # the speed cue alone waits for the load
    # a band wider than the swing height holds the (unobserved) first stance through the swing
    assert run(ContactTracker(ContactTrackerConfig(contact_height_band_m=0.1)), samples) == []


def test_foot_velocity_from_base_twist_and_joint_rates():
    s = sample_at(0.0, np.zeros((4, 3)), dq=0.5, vel=(0.2, -0.1, 0.0))
    s = ProprioSample.from_mapping({**s.to_mapping(), "base_ang_vel_odom": [0.0, 0.0, 1.0]})
    v = s.foot_vel_odom()
    rel = s.foot_pos_odom - s.base_pos_odom
    expected = np.array([0.2, -0.1, 0.0]) + np.cross([0.0, 0.0, 1.0], rel) + (J_LEG @ np.full(3, 0.5))
    np.testing.assert_allclose(v, expected, atol=1e-12)
    np.testing.assert_allclose(v[0, :2], [0.2 - 0.14 - 0.145, -0.1 + 0.19 + 0.16], atol=1e-12)


def test_contact_flags_override_the_force_detector():
    flags = lambda t: 0.12 <= t < 0.26  # noqa: E731
    got = run(ContactTracker(), one_foot_stream(trapezoid_n, flags_of_t=flags))
    assert len(got) == 1
    o = got[0][1]
    assert o.touchdown_s == pytest.approx(0.12) and o.liftoff_s == pytest.approx(0.26)
    # flags on a foot that carries no force: a contact is still reported, with zero traction confidence
    got = run(ContactTracker(), one_foot_stream(lambda t: 0.0, flags_of_t=flags))
    assert len(got) == 1 and got[0][1].mean_normal_grf_n == pytest.approx(0.0, abs=1e-6)
    assert got[0][1].confidence("traction_index") == 0.0 and got[0][1].rejected


def test_contact_already_in_stance_at_the_first_sample_is_dropped():
    loaded_first = lambda t: 80.0 if t < 0.1 else trapezoid_n(t, t_up=0.2, t_down=0.35)  # noqa: E731
    got = run(ContactTracker(), one_foot_stream(loaded_first))
    assert len(got) == 1 and got[0][1].touchdown_s > 0.2


def test_stamps_must_increase_and_reset_forgets_state():
    tracker = ContactTracker()
    samples = one_foot_stream(trapezoid_n)
    run(tracker, samples[:100])
    assert tracker.in_stance[0]
    with pytest.raises(ValueError, match="stamps must increase"):
        tracker.update(samples[99])
    tracker.reset()
    assert not tracker.in_stance.any()
    assert len(run(tracker, samples)) == 1
    with pytest.raises(TypeError, match="ProprioSample"):
        tracker.update({"stamp_s": 1.0})


def test_support_plane_uses_flags_or_the_trackers_stance_state():
    tilt = np.arctan(0.2)
    pos = np.c_[FEET_XY, 0.2 * FEET_XY[:, 0]]
    F_on = np.tile([0.0, 0.0, 60.0], (4, 1))
    n_on = 50
    stamps = DT * np.arange(n_on + 2)
    forces = [np.zeros((4, 3))] + [F_on] * n_on + [np.zeros((4, 3))]
    flagged = [sample_at(t, F, pos, flags=np.full(4, bool(F.any()))) for t, F in zip(stamps, forces)]
    got = run(ContactTracker(), flagged)
    assert len(got) == 4  # flags: the plane is tilted on every stance sample, the liftoff one carries 0 N
    for _, o in got:
        assert o.mean_normal_grf_n == pytest.approx(60.0 * np.cos(tilt) * n_on / (n_on + 1), rel=1e-3)
    got = run(ContactTracker(), [sample_at(t, F, pos) for t, F in zip(stamps, forces)])
    # no flags: at the touchdown sample the tracker's state is still "swing" -> horizontal plane
    expected = (60.0 + (n_on - 1) * 60.0 * np.cos(tilt)) / (n_on + 1)
    for _, o in got:
        assert o.mean_normal_grf_n == pytest.approx(expected, rel=1e-3)
