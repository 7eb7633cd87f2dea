"""The five indicators and their confidences from a stance record (Sec. III-B), the config and
the outcome summary, on synthetic records."""

from __future__ import annotations

import numpy as np
import pytest

from tests.traversability.contact_streams import DT, G
from traversability.contacts.grf import GrfConfig
from traversability.contacts.indicators import INDICATORS
from traversability.contacts.tracker import (
    GO2_MASS_KG,
    ContactTracker,
    ContactTrackerConfig,
    StanceRecord,
    outcome_from_stance,
    summarize_outcomes,
)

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
