"""Path measures shared by all planners."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.costmap import Costmap
from planning.evaluate import bad_fraction, path_cost_integral, resample_path


def test_cost_integral_of_a_straight_line():
    tau = np.ones((100, 20))
    tau[50:, :] = 0.5
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    path = np.array([[1.0, 1.0, 0.0], [9.0, 1.0, 0.0]])
    expected = 4.0 * (1 - 0.015) + 4.0 * ((1 - 0.015) + 2.0 * 0.5)
    assert path_cost_integral(cm, path) == pytest.approx(expected, rel=1e-3)
    lethal = Costmap.from_tau(np.where(np.arange(100)[:, None] == 60, 0.0, tau), (0, 0), 0.1)
    assert math.isinf(path_cost_integral(lethal, path))


def test_bad_fraction_and_resampling():
    path = np.array([[0.0, 0.0], [4.0, 0.0]])
    assert bad_fraction(path, lambda x, y: x < 1.0) == pytest.approx(0.75, abs=0.02)
    pts = resample_path(path, 0.3)
    assert np.max(np.diff(pts[:, 0])) <= 0.3 + 1e-9 and pts[-1, 0] == 4.0
