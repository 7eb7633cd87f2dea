"""Property scores: orientation, fixed percentiles, unclipped variances (Sec. III-C)."""

from __future__ import annotations

import numpy as np
import pytest

from traversability.contacts.indicators import SIGNS
from traversability.learning.scoring import ScoreNormalizer


def test_orientation_and_percentiles():
    rng = np.random.default_rng(0)
    ref = rng.uniform(0, 10, size=(10000, 5))
    s = ScoreNormalizer.from_reference(ref)
    oriented = ref * np.asarray(SIGNS)
    np.testing.assert_allclose(s.p5, np.percentile(oriented, 5, axis=0))
    np.testing.assert_allclose(s.p95, np.percentile(oriented, 95, axis=0))
    # a larger raw slip (index 0, sign -1) scores lower; a larger traction (index 2) higher
    lo = s.score(np.full((1, 5), 2.0))
    hi = s.score(np.full((1, 5), 8.0))
    assert lo[0, 0] > hi[0, 0] and lo[0, 3] > hi[0, 3]
    assert lo[0, 1] < hi[0, 1] and lo[0, 2] < hi[0, 2] and lo[0, 4] < hi[0, 4]
    # 90 % of the reference lies strictly inside (0, 1), the tails are clipped
    sc = s.score(ref)
    assert sc.min() == 0.0 and sc.max() == 1.0
    inside = np.mean((sc > 0) & (sc < 1), axis=0)
    np.testing.assert_allclose(inside, 0.9, atol=0.01)


def test_variance_scaled_by_squared_interval_and_not_clipped():
    s = ScoreNormalizer(p5=(-1, 0, 0, -4, 0), p95=(1, 2, 0.5, 0, 1000))
    var = np.array([[1.0, 1.0, 1.0, 1.0, 1.0], [1e6, 0, 0, 0, 0]])
    out = s.scale_variance(var)
    np.testing.assert_allclose(out[0], 1.0 / np.array([4.0, 4.0, 0.25, 16.0, 1e6]))
    assert out[1, 0] == pytest.approx(2.5e5)  # far above 1: not clipped
    assert s.score(np.array([[0.0, 1.0, 0.25, 2.0, 500.0]])) == pytest.approx(np.full((1, 5), 0.5))


def test_round_trip_and_checks():
    s = ScoreNormalizer.from_reference(np.random.default_rng(1).normal(size=(50, 5)))
    assert ScoreNormalizer.from_dict(s.to_dict()) == s
    with pytest.raises(ValueError, match=r"property\(ies\) \[2\]"):
        ScoreNormalizer(p5=(0, 0, 1, 0, 0), p95=(1, 1, 1, 1, 1))
    with pytest.raises(ValueError, match="unknown"):
        ScoreNormalizer.from_dict({"p5": [0] * 5, "p95": [1] * 5, "p50": 1})
    with pytest.raises(ValueError, match="5 properties"):
        s.score(np.zeros((3, 4)))


def test_constant_reference_gets_narrow_interval():
    ref = np.ones((20, 5))
    s = ScoreNormalizer.from_reference(ref, min_width=1e-3)
    np.testing.assert_allclose(s.width, 1e-3)
    assert np.all(s.score(ref) == 0.5)
