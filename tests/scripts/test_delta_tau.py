"""Delta tau: border exclusion, per-surface-and-run averaging, errors."""

from __future__ import annotations

import numpy as np
import pytest

from scripts.experiments.map_metrics import NO_LABEL, delta_tau, interior_mask, label_raster


def _two_surfaces(n=40):
    lab = np.zeros((n, n), dtype=int)
    lab[n // 2 :, :] = 1  # x >= half: surface 1
    return lab


def test_interior_mask_drops_cells_within_border():
    lab = _two_surfaces()
    inner = interior_mask(lab, border_m=0.2, resolution_m=0.1)
    # centres 0.05 and 0.15 m from the border are dropped, 0.25 m kept, on both sides
    assert not inner[18:22].any()
    assert inner[17].all() and inner[22].all() and inner[:17].all() and inner[23:].all()
    assert interior_mask(lab, 0.0, 0.1).all()
    lab[0, 0] = NO_LABEL
    assert not interior_mask(lab, 0.0, 0.1)[0, 0]


def test_delta_tau_excludes_border_cells():
    lab = _two_surfaces()
    tau = np.where(lab == 0, 0.8, 0.3)
    tau[18:22] = 0.0  # blur across the border: excluded
    tau[:5, :5] = np.nan  # unmapped cells are ignored
    r = delta_tau([tau], [lab], {0: True, 1: False}, border_m=0.2, resolution_m=0.1)
    assert r.delta_tau == pytest.approx(0.5)
    assert r.per_surface == {0: pytest.approx(0.8), 1: pytest.approx(0.3)}
    assert r.cells_per_surface[0] == 18 * 40 - 25
    assert delta_tau(tau, lab, {0: True, 1: False}, border_m=0.0).delta_tau < 0.45


def test_delta_tau_averages_within_surface_and_run_first():
    lab = _two_surfaces()
    run1 = np.where(lab == 0, 0.9, 0.2)  # sees both surfaces fully
    run2 = np.full(lab.shape, np.nan)
    run2[:3, :3] = 0.5  # sees a small piece of surface 0 only
    r = delta_tau([run1, run2], [lab, lab], {0: True, 1: False}, border_m=0.2)
    assert r.per_surface[0] == pytest.approx(0.7)  # not area-weighted (that would be ~0.89)
    assert r.per_surface[1] == pytest.approx(0.2)
    assert r.delta_tau == pytest.approx(0.5)
    assert r.per_run[1] == {0: pytest.approx(0.5)}
    d = r.to_dict({0: "floor", 1: "ice"})
    assert d["per_surface_tau"] == {"floor": pytest.approx(0.7), "ice": pytest.approx(0.2)}


def test_delta_tau_several_surfaces_per_class_and_missing_class():
    lab = np.zeros((60, 20), dtype=int)
    lab[20:40] = 1
    lab[40:] = 2
    tau = np.choose(lab, [0.9, 0.4, 0.2]).astype(float)
    r = delta_tau(tau, lab, {0: True, 1: False, 2: False})
    assert r.tau_unfavorable == pytest.approx(0.3) and r.delta_tau == pytest.approx(0.6)
    only_fav = np.where(lab == 0, tau, np.nan)
    assert np.isnan(delta_tau(only_fav, lab, {0: True, 1: False, 2: False}).delta_tau)
    assert delta_tau(only_fav, lab, {0: True, 1: False, 2: False}).to_dict()["delta_tau"] is None


def test_delta_tau_argument_errors():
    lab = _two_surfaces()
    tau = np.zeros(lab.shape)
    with pytest.raises(ValueError, match=r"\[1\]"):
        delta_tau(tau, lab, {0: True})
    with pytest.raises(ValueError, match="differ"):
        delta_tau(tau[:-1], lab, {0: True, 1: False})
    with pytest.raises(ValueError, match="integers"):
        delta_tau(tau, lab.astype(float), {0: True, 1: False})
    with pytest.raises(ValueError, match="one label raster per tau map"):
        delta_tau([tau, tau], [lab], {0: True, 1: False})


def test_label_raster_rect_polygon_and_order():
    lab = label_raster(
        (0.0, 0.0),
        (30, 20),
        0.1,
        [(1, (1.0, 0.5, 2.0, 1.5)), (2, [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])],
        default_label=0,
    )
    assert lab.shape == (30, 20) and lab.dtype.kind == "i"
    assert lab[25, 10] == 0 and lab[9, 19] == 0
    assert lab[2, 2] == 2 and lab[18, 0] == 2 and lab[5, 17] == 0  # triangle: x + y < 2
    assert lab[12, 9] == 1  # (1.25, 0.95): in the rectangle, outside the triangle
    assert lab[10, 5] == 2  # (1.05, 0.55): in both; the later region wins
    assert lab[9, 5] == 2 and lab[20, 5] == 0  # rectangle is [x0, x1) x [y0, y1)
    with pytest.raises(ValueError, match="region 0"):
        label_raster((0, 0), (3, 3), 0.1, [(1, [[0, 0], [1, 1]])])
