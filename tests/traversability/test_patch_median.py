"""The patch depth median equals ``np.nanmedian`` bit for bit (issue 22: a plain sort instead of numpy's masked median)."""

from __future__ import annotations

import warnings

import numpy as np

from traversability.perception.footprints import nanmedian_last_axis

RNG = np.random.default_rng(22)


def test_nanmedian_last_axis_equals_numpy():
    for k in (1, 2, 5, 324):
        x = RNG.normal(size=(40, 12, k)) * RNG.choice([1e-3, 1.0, 8.0])
        x[RNG.uniform(size=x.shape) < RNG.uniform(0.0, 1.0)] = np.nan
        x[0, :] = np.nan  # rows with no valid value
        x[1, :, : k // 2] = 0.5  # ties
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ref = np.nanmedian(x, axis=-1)
        assert np.array_equal(nanmedian_last_axis(x), ref, equal_nan=True)
