"""Distance diagnosis: per-bin MAE and epistemic variance, per surface; the far/near ratio; old shards."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from traversability.learning.distance_diagnosis import distance_diagnosis, distance_figure


def _case(n=400, seed=0):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.0, 2.0, n)
    Y = rng.normal(size=(n, 5))
    err = 0.1 * (1 + np.floor(d / 0.5))[:, None]  # |error| 0.1, 0.2, 0.3, 0.4 by bin
    sign = np.where(rng.random((n, 5)) < 0.5, -1.0, 1.0)
    var = np.full((n, 5), 4.0) * (1 + np.floor(d / 0.5))[:, None]
    pred = SimpleNamespace(mean=Y + sign * err, var_epistemic=var)
    surface = np.where(np.arange(n) % 2 == 0, "grass", "wet")
    return pred, Y, np.ones((n, 5)), d, surface


def test_bins_report_mae_and_standardised_epistemic_variance():
    pred, Y, C, d, surface = _case()
    out = distance_diagnosis(pred, Y, C, d, surface, y_std=np.full(5, 2.0))
    assert out["available"] and out["bins_lo_m"] == [0.0, 0.5, 1.0, 1.5]
    slip = out["groups"]["all"]["planar_slip_m"]
    assert slip["mae"] == pytest.approx([0.1, 0.2, 0.3, 0.4])
    assert slip["epistemic_var"] == pytest.approx([1.0, 2.0, 3.0, 4.0])  # var / std^2
    assert slip["far_to_near_mae"] == pytest.approx(4.0)
    assert set(out["groups"]) == {"all", "grass", "wet"}
    assert sum(out["groups"]["grass"]["count"]) == 200


def test_sparse_bins_are_not_populated_and_zero_confidence_is_left_out():
    pred, Y, C, d, surface = _case()
    d = np.where(d >= 1.5, 1.5 + 0.01 * (np.arange(len(d)) % 3), d)
    keep_far = np.flatnonzero(d >= 1.5)[:5]
    d[np.flatnonzero(d >= 1.5)[5:]] = 0.2  # only 5 samples left in the farthest bin
    C[:, 0] = np.where(np.arange(len(d)) % 4 == 0, 0.0, 1.0)
    out = distance_diagnosis(pred, Y, C, d, surface, y_std=np.ones(5), min_count=20)
    slip = out["groups"]["all"]["planar_slip_m"]
    assert slip["farthest_populated_bin"] == 2 and len(keep_far) == 5
    assert slip["n"][0] == int(((d < 0.5) & (C[:, 0] > 0)).sum())


def test_samples_without_a_view_distance_say_so():
    pred, Y, C, _d, surface = _case(50)
    out = distance_diagnosis(pred, Y, C, np.full(50, np.nan), surface, y_std=np.ones(5))
    assert out == {"available": False, "reason": "no sample of the test split records its view distance"}
    distance_figure(out)  # draws the reason instead of failing


def test_association_reports_the_view_distance():
    from traversability.perception.association import AssociationHistory

    h = AssociationHistory()
    corners = np.array([[[3.0, 4.0], [3.2, 4.0], [3.2, 4.2], [3.0, 4.2]]])
    h.add_frame(1.0, corners, np.ones((1, 2), np.float32), camera_xy=(0.1, 0.1))
    assert h.lookup(3.1, 4.1, 1.5).view_distance_m == pytest.approx(5.0, abs=1e-5)
    h.add_frame(2.0, corners, np.ones((1, 2), np.float32))  # no camera position: NaN
    assert np.isnan(h.lookup(3.1, 4.1, 2.5).view_distance_m)


def test_shards_store_the_view_distance_and_older_shards_load_as_nan(tmp_path):
    from traversability.learning.dataset import ShardWriter, load_samples_counted

    with ShardWriter(tmp_path / "new", shard_size=8) as w:
        for k in range(3):
            w.append(np.ones(4), np.zeros(5), np.ones(5), "s", float(k), 0, 0.0, 0.0, "grass", view_distance_m=1.5 + k)
    assert load_samples_counted(tmp_path / "new")[0].view_distance_m.tolist() == [1.5, 2.5, 3.5]
    old = tmp_path / "old"
    old.mkdir()
    with np.load(next((tmp_path / "new").glob("shard_*.npz"))) as z:
        np.savez(old / "shard_000000.npz", **{k: z[k] for k in z.files if k != "view_distance_m"})
    assert np.isnan(load_samples_counted(old)[0].view_distance_m).all()
