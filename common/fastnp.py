"""numpy calls on tiny arrays without their per-call Python wrappers (same kernels, same numbers).

The control tick and the contact tracker run 3 x 3 solves, SVDs and finiteness checks on
(4, 3, 3) arrays 250 times a second. ``np.linalg.solve`` / ``svd`` wrap one LAPACK gufunc
in type checks and an ``errstate`` block, and ``np.all(np.isfinite(x))`` goes through
``_wrapreduction``; on such arrays the wrappers cost several times the work. The functions
here call the same gufuncs with the same signatures, so their results are bit-identical,
and hand every other case (other dtypes or shapes, a singular or non-converging input) to
numpy's public function, which then behaves (and raises) as it always did.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numpy's own gufuncs behind np.linalg (private; the names of numpy 2.x)
    from numpy.linalg import _umath_linalg
except ImportError:  # pragma: no cover - another numpy layout: the public path only
    _umath_linalg = None
_SOLVE = getattr(_umath_linalg, "solve", None)
_SVD_VALUES = getattr(_umath_linalg, "svd", None)
_SVD_FULL = getattr(_umath_linalg, "svd_f", None)
_F64 = np.dtype(np.float64)
_SUM = np.add.reduce  # what ndarray.sum() calls (axis None), without its Python wrapper (_methods._sum)


def array_sum(x: np.ndarray) -> float:
    """``x.sum()`` of a float array (the same reduction, without numpy's Python wrapper)."""
    return _SUM(x, None)


def _plain(a: np.ndarray) -> bool:
    return type(a) is np.ndarray and a.dtype == _F64 and a.ndim >= 2


def all_finite(x: np.ndarray) -> bool:
    """``bool(np.all(np.isfinite(x)))`` for a float64 array: a finite sum proves it at once.

    (Finite values whose sum overflows, beyond 1.8e308, take numpy's check, after numpy's
    overflow warning.)"""
    return math.isfinite(_SUM(x, None)) or bool(np.all(np.isfinite(x)))


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for float64 stacks a (..., n, n), b (..., n, k).

    A singular matrix gives NaN in the gufunc's result (with numpy's RuntimeWarning for
    the invalid value); such a result is recomputed by ``np.linalg.solve``, which then
    raises ``LinAlgError`` as it always did.
    """
    if _SOLVE is not None and _plain(a) and _plain(b) and a.ndim == b.ndim:
        x = _SOLVE(a, b, signature="dd->d")
        if math.isfinite(_SUM(x, None)):
            return x
    return np.linalg.solve(a, b)


def singular_values(a: np.ndarray) -> np.ndarray:
    """``np.linalg.svd(a, compute_uv=False)`` for a float64 stack a (..., m, n)."""
    if _SVD_VALUES is not None and _plain(a):
        s = _SVD_VALUES(a, signature="d->d")
        if math.isfinite(_SUM(s, None)):
            return s
    return np.linalg.svd(a, compute_uv=False)


def svd_full(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``np.linalg.svd(a, full_matrices=True)`` as (u, s, vh) for a float64 stack a (..., m, n)."""
    if _SVD_FULL is not None and _plain(a):
        u, s, vh = _SVD_FULL(a, signature="d->ddd")
        if math.isfinite(_SUM(s, None)):
            return u, s, vh
    u, s, vh = np.linalg.svd(a, full_matrices=True)
    return u, s, vh
