"""Promotion gate, Eq. (paper_promotion_gate): truth table, tolerances, non-finite values."""

from __future__ import annotations

import math

import pytest

from traversability.continual import gate
from traversability.continual.config import ContinualConfig
from traversability.continual.gate import GateConfig, anchor_limit, decide

CLP = GateConfig()
REPLAY = GateConfig(use_anchor=False)
NAIVE = GateConfig(use_recent=False, use_anchor=False)


def test_defaults_are_the_papers():
    assert CLP.delta_min == 0.0 and CLP.rho_max == 0.0015


@pytest.mark.parametrize(
    "rec_cand, anc_cand, reason",
    [
        (0.9, 2.0, gate.PROMOTED),  # both better
        (0.9, 2.003, gate.PROMOTED),  # anchor exactly at the limit 2 + 0.0015 * 2
        (0.9, 2.0031, gate.ANCHOR_REJECTED),  # just over the limit
        (1.0, 1.0, gate.RECENT_REJECTED),  # equal recent NLL is not a strict improvement
        (1.1, 1.0, gate.RECENT_REJECTED),
        (1.1, 3.0, gate.RECENT_REJECTED),  # both fail: counted as recent rejection
    ],
)
def test_truth_table_clp(rec_cand, anc_cand, reason):
    d = decide(1.0, rec_cand, 2.0, anc_cand, CLP)
    assert d.reason == reason
    assert d.promote == (reason == gate.PROMOTED)
    assert d.anchor_limit == pytest.approx(2.003)


def test_strict_improvement_with_delta_min():
    cfg = GateConfig(delta_min=0.1)
    assert not decide(1.0, 0.9, 2.0, 2.0, cfg).promote  # exactly delta_min better: not enough
    assert decide(1.0, 0.8999, 2.0, 2.0, cfg).promote


def test_rho_max_tolerance_uses_absolute_value_for_negative_nll():
    # J_anc(cur) = -2: limit is -2 + 0.0015 * 2 = -1.997 (a small increase allowed, not a decrease required)
    assert anchor_limit(-2.0, 0.0015) == pytest.approx(-1.997)
    assert decide(1.0, 0.5, -2.0, -1.9971, CLP).promote
    assert decide(1.0, 0.5, -2.0, -1.9969, CLP).reason == gate.ANCHOR_REJECTED


def test_anchor_near_zero_uses_the_floor():
    # |J_anc(cur)| = 0 < 1e-6: tolerance is rho_max * 1e-6 = 1.5e-9
    assert anchor_limit(0.0, 0.0015) == pytest.approx(1.5e-9)
    assert decide(1.0, 0.5, 0.0, 1.4e-9, CLP).promote
    assert decide(1.0, 0.5, 0.0, 1.6e-9, CLP).reason == gate.ANCHOR_REJECTED
    assert anchor_limit(1e-8, 0.0015) == pytest.approx(1e-8 + 1.5e-9)


def test_rho_zero_allows_no_increase():
    cfg = GateConfig(rho_max=0.0)
    assert decide(1.0, 0.5, 2.0, 2.0, cfg).promote
    assert not decide(1.0, 0.5, 2.0, 2.0 + 1e-12, cfg).promote


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("cfg", [CLP, REPLAY, NAIVE])
def test_non_finite_candidate_rejected_for_every_variant(bad, cfg):
    for args in ((1.0, bad, 2.0, 2.0), (1.0, 0.5, 2.0, bad)):
        d = decide(*args, cfg)
        used = (args[1] is bad and cfg.use_recent) or (args[3] is bad and cfg.use_anchor)
        if used:
            assert d.reason == gate.NON_FINITE and not d.promote
    d = decide(1.0, 0.5, 2.0, 1.0, cfg, candidate_finite=False)
    assert d.reason == gate.NON_FINITE and not d.promote


def test_minus_inf_candidate_nll_is_not_a_huge_improvement():
    assert decide(1.0, -math.inf, 2.0, 1.0, CLP).reason == gate.NON_FINITE


def test_current_non_finite_is_an_error():
    with pytest.raises(ValueError, match="j_anc_cur"):
        decide(1.0, 0.5, math.nan, 1.0, CLP)
    with pytest.raises(ValueError, match="j_rec_cur"):
        decide(math.inf, 0.5, 1.0, 1.0, REPLAY)


def test_ablations():
    # replay: anchor ignored, recent still required
    assert decide(1.0, 0.9, 2.0, 50.0, REPLAY).promote
    assert decide(1.0, 1.1, 2.0, 1.0, REPLAY).reason == gate.RECENT_REJECTED
    # naive: everything finite is promoted
    assert decide(1.0, 5.0, 2.0, 50.0, NAIVE).promote


def test_variant_switches():
    assert ContinualConfig(variant="clp").gate() == GateConfig(use_recent=True, use_anchor=True)
    assert ContinualConfig(variant="replay").gate() == GateConfig(use_recent=True, use_anchor=False)
    assert ContinualConfig(variant="naive").gate() == GateConfig(use_recent=False, use_anchor=False)


def test_config_errors_name_the_key():
    with pytest.raises(ValueError, match="rho_maxx"):
        GateConfig.from_dict({"rho_maxx": 0.1})
    with pytest.raises(ValueError, match="rho_max"):
        GateConfig(rho_max=-0.1)
    with pytest.raises(ValueError, match="delta_min"):
        GateConfig(delta_min=math.nan)
    assert GateConfig.from_dict({"rho_max": 0.01}).rho_max == 0.01
