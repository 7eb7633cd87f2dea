"""ContactTracker and the five indicators with their confidences (Sec. III-B), on synthetic data."""

from __future__ import annotations

import numpy as np
import pytest

from traversability.contacts.grf import GrfConfig
from traversability.contacts.indicators import INDICATORS
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import (
    GO2_MASS_KG,
    ContactTracker,
    ContactTrackerConfig,
    StanceRecord,
    outcome_from_stance,
    summarize_outcomes,
)

DT = 0.002
G = 9.81
J_LEG = np.array([[0.0, -0.19, -0.10], [0.32, 0.0, 0.0], [0.03, 0.05, 0.17]])
FEET_XY = np.array([[0.19, 0.14], [0.19, -0.14], [-0.19, 0.14], [-0.19, -0.14]])
#: plain force hysteresis: the light-contact gate off
FORCE_ONLY = ContactTrackerConfig(still_foot_speed_m_per_s=0.0, contact_height_band_m=0.0)


def sample_at(t, force_odom, foot_pos=None, flags=None, dq=1.0, vel=(0.3, 0.0, 0.0)):
    """Identity base orientation; torques that hold ``force_odom`` (4, 3): tau = -J^T F."""
    J = np.repeat(J_LEG[None], 4, axis=0)
    tau = -np.einsum("lij,li->lj", J, np.asarray(force_odom, float)).reshape(12)
    if foot_pos is None:
        foot_pos = np.c_[FEET_XY, np.zeros(4)]
    return ProprioSample(
        stamp_s=t,
        q=np.zeros(12),
        dq=np.full(12, dq),
        tau=tau,
        base_pos_odom=[0, 0, 0.3],
        base_quat_odom=[0, 0, 0, 1],
        base_lin_vel_odom=vel,
        base_ang_vel_odom=np.zeros(3),
        foot_pos_odom=foot_pos,
        foot_jacobians_base=J,
        contact_flags=flags,
    )


def trapezoid_n(t, t_up=0.1, t_down=0.301, rate=4000.0, low=2.0, high=80.0):
    """Normal force of one stance: ramps at ``rate`` N/s from ``low`` to ``high`` and back."""
    return np.clip(np.minimum(low + rate * (t - t_up), low + rate * (t_down - t)), low, high)


def run(tracker, samples):
    """Feed samples; return [(stamp of the sample that emitted it, outcome)]."""
    out = []
    for s in samples:
        out += [(s.stamp_s, o) for o in tracker.update(s)]
    return out


def one_foot_stream(fn_of_t, t_end=0.45, slide_m_per_s=0.05, traction=0.3, flags_of_t=None):
    samples = []
    for t in np.arange(0.0, t_end, DT):
        fn = float(fn_of_t(t))
        F = np.tile([0.0, 0.0, 2.0], (4, 1))
        F[0] = [traction * fn, 0.0, fn]
        pos = np.c_[FEET_XY, np.zeros(4)]
        pos[0, 0] += slide_m_per_s * t
        flags = None if flags_of_t is None else np.array([flags_of_t(t), False, False, False])
        samples.append(sample_at(t, F, pos, flags))
    return samples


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


# ---------------------------------------------------------------- indicator and confidence formulas


def record(n=40, dt=DT, fn=60.0, ft=12.0, kappa=0.2, power=40.0, speed=0.3, slide=(0.003, 0.004), foot=2):
    t = dt * np.arange(n)
    full = lambda v: np.broadcast_to(np.asarray(v, float), (n,)).copy()  # noqa: E731
    pos = np.zeros((n, 3))
    pos[:, :2] = np.outer(t / t[-1] if n > 1 else np.zeros(n), slide)
    return StanceRecord(
        foot=foot,
        stamps_s=t + 1.0,
        foot_pos_odom=pos,
        normal_n=full(fn),
        tangential_norm_n=full(ft),
        kappa=full(kappa),
        power_abs_w=full(power),
        speed_xy_m_per_s=full(speed),
    )


def test_indicator_values_from_a_stance_record():
    fn = np.linspace(10.0, 90.0, 40)
    o = outcome_from_stance(record(fn=fn, ft=0.25 * fn), robot_mass_kg=10.0, g=10.0)
    assert o.foot_name == "RL" and o.touchdown_s == pytest.approx(1.0)
    assert o.liftoff_s == pytest.approx(1.0 + 39 * DT)
    assert o.planar_slip_m == pytest.approx(0.005)  # |(3, 4)| mm
    assert o.mean_normal_grf_n == pytest.approx(50.0)
    assert o.traction_index == pytest.approx(12.5 / 51.0)
    assert o.cost_of_transport == pytest.approx(40.0 / (10.0 * 10.0 * 0.3))
    # window [t_td, t_td + 50 ms] = samples 0..25
    assert o.n_touchdown_samples == 26
    assert o.loading_rate_n_per_s == pytest.approx((fn[25] - fn[0]) / (25 * DT))
    assert [o.confidence(k) for k in INDICATORS] == [1.0] * 5
    assert o.as_dict()["c_planar_slip_m"] == 1.0 and o.as_dict()["foot_name"] == "RL"
    with pytest.raises(KeyError, match="slip"):
        o.confidence("slip")


@pytest.mark.parametrize("n, expected", [(1, 0.04), (10, 0.4), (25, 1.0), (100, 1.0)])
def test_slip_confidence_is_samples_over_n_min(n, expected):
    assert outcome_from_stance(record(n=n)).c[0] == pytest.approx(expected)


@pytest.mark.parametrize("kappa, expected", [(0.0, 0.0), (0.02, 0.2), (0.05, 0.5), (0.1, 1.0), (0.9, 1.0)])
def test_force_confidence_is_kappa_over_kappa_min(kappa, expected):
    o = outcome_from_stance(record(kappa=kappa))
    assert o.c[1] == pytest.approx(expected)
    assert o.c[2] == pytest.approx(expected)  # 60 N >> 10 eps_F
    assert o.c[4] == pytest.approx(expected)  # the touchdown window has the same kappa


@pytest.mark.parametrize("fn, expected", [(0.0, 0.0), (2.5, 0.25), (-5.0, 0.5), (10.0, 1.0), (300.0, 1.0)])
def test_traction_confidence_scales_with_the_normal_load(fn, expected):
    o = outcome_from_stance(record(fn=fn, kappa=0.05))
    assert o.c[2] == pytest.approx(0.5 * expected)
    assert o.traction_index == pytest.approx(12.0 / (abs(fn) + 1.0))


@pytest.mark.parametrize("speed, expected", [(0.0, 0.0), (0.049, 0.0), (0.05, 1.0), (1.2, 1.0)])
def test_cot_confidence_is_an_indicator_of_minimum_speed(speed, expected):
    o = outcome_from_stance(record(speed=speed))
    assert o.c[3] == expected
    if speed == 0.0:
        assert np.isnan(o.cost_of_transport)
    else:
        assert o.cost_of_transport == pytest.approx(40.0 / (GO2_MASS_KG * G * speed))


@pytest.mark.parametrize("dt, n_td, expected", [(0.06, 1, 0.0), (0.04, 2, 2 / 3), (0.02, 3, 1.0), (0.01, 6, 1.0)])
def test_loading_rate_needs_two_samples_in_the_50ms_window(dt, n_td, expected):
    fn = 30.0 + 1000.0 * dt * np.arange(10)  # 1000 N/s
    o = outcome_from_stance(record(n=10, dt=dt, fn=fn))
    assert o.n_touchdown_samples == n_td
    assert o.c[4] == pytest.approx(expected)
    if n_td < 2:
        assert np.isnan(o.loading_rate_n_per_s)
    else:
        assert o.loading_rate_n_per_s == pytest.approx(1000.0)


def test_loading_rate_uses_valid_force_samples_only():
    fn = 30.0 + 2000.0 * DT * np.arange(40)
    fn[0] = np.nan  # t_a is the first *valid* sample
    o = outcome_from_stance(record(fn=fn))
    assert o.n_touchdown_samples == 25 and o.n_force_samples == 39
    assert o.loading_rate_n_per_s == pytest.approx(2000.0)
    kappa = np.full(40, 0.2)
    kappa[:26] = 0.03  # poorly conditioned only in the touchdown window
    o = outcome_from_stance(record(kappa=kappa))
    assert o.c[4] == pytest.approx(0.3) and o.c[1] == pytest.approx(min(1.0, (26 * 0.03 + 14 * 0.2) / 40 / 0.1))


def test_missing_measurements_give_zero_confidence():
    o = outcome_from_stance(record(fn=np.nan))
    assert o.n_force_samples == 0 and np.all(np.isnan(o.y[1:3])) and np.isnan(o.y[4])
    assert o.c.tolist() == [1.0, 0.0, 0.0, 1.0, 0.0] and o.rejected
    o = outcome_from_stance(record(speed=np.nan))
    assert np.isnan(o.cost_of_transport) and o.c[3] == 0.0
    o = outcome_from_stance(record(power=np.nan))
    assert np.isnan(o.cost_of_transport) and o.c[3] == 0.0
    pos_missing = record()
    pos = pos_missing.foot_pos_odom.copy()
    pos[-1] = np.nan
    o = outcome_from_stance(StanceRecord(**{**pos_missing.__dict__, "foot_pos_odom": pos}))
    assert np.isnan(o.planar_slip_m) and o.c[0] == 0.0 and o.rejected
    # partial gaps only thin the samples out
    speed = np.full(40, 0.3)
    speed[::2] = np.nan
    assert outcome_from_stance(record(speed=speed)).c[3] == 1.0


def test_rejection_rule_is_min_confidence_below_a_quarter():
    cfg8 = ContactTrackerConfig(n_min_samples=8)
    o = outcome_from_stance(record(n=2), cfg8)  # c_slip = 2/8 = 0.25 exactly, c_load = 2/3
    assert o.c.min() == pytest.approx(0.25) and not o.rejected
    o = outcome_from_stance(record(n=2), ContactTrackerConfig(n_min_samples=9))
    assert o.c.min() == pytest.approx(2 / 9) and o.rejected
    assert outcome_from_stance(record(kappa=0.024)).rejected
    assert not outcome_from_stance(record(kappa=0.026)).rejected
    strict = ContactTrackerConfig(reject_below=0.9)
    assert outcome_from_stance(record(kappa=0.08), strict).rejected


def test_stance_record_checks_its_inputs():
    r = record()
    with pytest.raises(ValueError, match="normal_n"):
        StanceRecord(**{**r.__dict__, "normal_n": np.zeros(3)})
    with pytest.raises(ValueError, match="increasing"):
        StanceRecord(**{**r.__dict__, "stamps_s": np.zeros(40)})
    with pytest.raises(ValueError, match="foot"):
        StanceRecord(**{**r.__dict__, "foot": 4})


# ---------------------------------------------------------------- configuration and summary


def test_config_defaults_dict_and_yaml_loading(tmp_path):
    cfg = ContactTrackerConfig()
    assert (cfg.n_min_samples, cfg.kappa_min, cfg.v_min_m_per_s, cfg.eps_f_n) == (25, 0.1, 0.05, 1.0)
    assert (cfg.reject_below, cfg.loading_window_s, cfg.grf.damping_mu) == (0.25, 0.05, 1e-3)
    cfg = ContactTrackerConfig.from_dict({"kappa_min": 0.2, "grf": {"damping_mu": 0.01}})
    assert cfg.kappa_min == 0.2 and cfg.grf == GrfConfig(damping_mu=0.01)
    path = tmp_path / "contacts.yaml"
    path.write_text("n_min_samples: 30\ngrf:\n  plane_min_spread_m: 0.05\n")
    cfg = ContactTrackerConfig.from_yaml(str(path))
    assert cfg.n_min_samples == 30 and cfg.grf.plane_min_spread_m == 0.05
    with pytest.raises(ValueError, match="n_min"):
        ContactTrackerConfig.from_dict({"n_min": 30})
    with pytest.raises(ValueError, match="damping"):
        ContactTrackerConfig.from_dict({"grf": {"damping": 0.1}})
    with pytest.raises(ValueError, match="liftoff_force_n"):
        ContactTrackerConfig(touchdown_force_n=10.0, liftoff_force_n=10.0)
    with pytest.raises(ValueError, match="n_min_samples"):
        ContactTrackerConfig(n_min_samples=0)
    with pytest.raises(ValueError, match="kappa_min"):
        ContactTrackerConfig(kappa_min=0.0)
    with pytest.raises(ValueError, match="robot_mass_kg"):
        ContactTracker(robot_mass_kg=-1.0)


def test_summary_gives_median_p90_and_acceptance_rate():
    good = [outcome_from_stance(record(fn=f)) for f in (20.0, 40.0, 60.0, 80.0)]
    bad = outcome_from_stance(record(fn=np.nan))
    s = summarize_outcomes(good + [bad])
    assert s["n_contacts"] == 5 and s["n_accepted"] == 4 and s["acceptance_rate"] == pytest.approx(0.8)
    assert s["mean_normal_grf_n"]["median"] == pytest.approx(50.0)
    assert s["mean_normal_grf_n"]["p90"] == pytest.approx(np.percentile([20, 40, 60, 80], 90))
    assert s["mean_normal_grf_n"]["n"] == 4
    empty = summarize_outcomes([])
    assert empty["n_contacts"] == 0 and np.isnan(empty["acceptance_rate"])
    assert np.isnan(empty["planar_slip_m"]["median"])
