"""Stacked small linear solves without ``numpy.linalg.solve``'s per-call Python overhead.

``np.linalg.solve`` wraps one LAPACK gufunc (``gesv`` per matrix) in type checks and an
``errstate`` block; for the 3 x 3 leg systems solved every control tick that wrapper costs
several times the solves. :func:`solve` calls the same gufunc with the same signature, so
its results are bit-identical, and hands anything else to ``np.linalg.solve``.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy's own gufunc behind np.linalg.solve (private, present in numpy 1.x and 2.x)
    from numpy.linalg import _umath_linalg
except ImportError:  # pragma: no cover - another numpy layout: the public path only
    _umath_linalg = None


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for float64 stacks a (..., n, n), b (..., n, k).

    A singular matrix gives NaN in the gufunc's result (with numpy's RuntimeWarning for
    the invalid value); such a result is recomputed by ``np.linalg.solve``, which then
    raises ``LinAlgError`` as it always did.
    """
    if (
        _umath_linalg is not None
        and type(a) is np.ndarray
        and type(b) is np.ndarray
        and a.dtype == np.float64
        and b.dtype == np.float64
        and a.ndim == b.ndim >= 2
    ):
        x = _umath_linalg.solve(a, b, signature="dd->d")
        if math.isfinite(x.sum()):
            return x
    return np.linalg.solve(a, b)
