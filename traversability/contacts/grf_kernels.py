"""The GRF estimate of :mod:`traversability.contacts.grf` as numba kernels (``GrfConfig.backend: compiled``).

The same quantities as the reference (Sec. III-B, Eq. paper_damped_grf), per leg and in plain
loops, with 3 x 3 linear algebra written out instead of LAPACK calls:

* the damped solve ``(J^T J + mu^2 I)^-1 tau`` by a Cholesky factorisation (the matrix is
  symmetric positive definite for ``mu > 0``; the reference's LAPACK ``gesv`` uses an LU
  factorisation); a singular matrix (``mu = 0``) falls back, as the reference does, to the
  pseudo-inverse, here from the eigen-decomposition of the symmetric matrix;
* ``kappa = sigma_min(J) / sigma_max(J)`` from a one-sided (Hestenes) Jacobi SVD of J, which
  keeps the small singular values' relative accuracy;
* the support plane's normal as the eigenvector of the smallest eigenvalue of the stance feet's
  scatter matrix (the right singular vector the reference takes from the centred points' SVD),
  and the spread test on the square root of the middle eigenvalue (the second singular value);
* the base orientation from the sample's quaternion, the rotation into odom and the split
  ``F_n = F . n``, ``F_t = F - F_n n`` (with ``||F_t||``);
* for the realised-force option (:mod:`traversability.contacts.grf_realised`), its checks and
  the inputs of its RNEA call: the free-flyer velocity, its backward difference and pinocchio's
  configuration (RNEA itself stays pinocchio's).

The results equal the reference's to rounding, not bit for bit (other operations in another
order): ``tests/traversability/test_grf_compiled.py`` compares both on random and recorded
samples, missing entries and degenerate planes included. Every jitted function the kernels
call lives in this file, since numba's cache checks only the kernel's own file
(:mod:`traversability.contacts.tracker_kernels`, which calls :func:`estimate`, pins this file's
source for that reason).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: cyclic Jacobi sweeps at most (3 x 3 converges in 4-6; the loop stops when a sweep rotates nothing)
_MAX_SWEEPS = 50
#: :func:`realised_state`'s outcomes: RNEA's inputs are set; the previous velocity is to be
#: forgotten; no force this sample (the new velocity is kept)
REALISED_OK, REALISED_FORGET, REALISED_NO_FORCE = 0, 1, 2


@njit(cache=True)
def _row_finite(J: np.ndarray) -> bool:
    for a in range(3):
        for b in range(3):
            if not math.isfinite(J[a, b]):
                return False
    return True


@njit(cache=True)
def _rotate_columns(M: np.ndarray, p: int, q: int, c: float, s: float) -> None:
    """Columns ``p, q`` of ``M`` (3 rows) times the plane rotation ``[[c, s], [-s, c]]``."""
    for k in range(3):
        mkp, mkq = M[k, p], M[k, q]
        M[k, p] = c * mkp - s * mkq
        M[k, q] = s * mkp + c * mkq


@njit(cache=True)
def _sym_eig3(A: np.ndarray, w: np.ndarray, V: np.ndarray) -> None:
    """Eigenvalues ``w`` (descending) and eigenvectors (columns of ``V``) of a symmetric 3 x 3 ``A``
    by cyclic Jacobi rotations (``A`` is not modified)."""
    S = A.copy()
    for a in range(3):
        for b in range(3):
            V[a, b] = 1.0 if a == b else 0.0
    for _ in range(_MAX_SWEEPS):
        rotated = False
        for p, q in ((0, 1), (0, 2), (1, 2)):
            apq = S[p, q]
            if apq == 0.0 or abs(apq) <= 1e-300:
                continue
            theta = (S[q, q] - S[p, p]) / (2.0 * apq)
            t = (1.0 if theta >= 0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
            if t == 0.0:
                continue
            rotated = True
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            _rotate_columns(S, p, q, c, s)  # S <- R^T S R: columns, then rows
            for k in range(3):
                spk, sqk = S[p, k], S[q, k]
                S[p, k] = c * spk - s * sqk
                S[q, k] = s * spk + c * sqk
            _rotate_columns(V, p, q, c, s)
        if not rotated:
            break
    # sort descending (three compare-and-swaps), the columns of V with them
    for j in range(3):
        w[j] = S[j, j]
    for i, j in ((0, 1), (1, 2), (0, 1)):
        if w[i] < w[j]:
            w[i], w[j] = w[j], w[i]
            for k in range(3):
                V[k, i], V[k, j] = V[k, j], V[k, i]


@njit(cache=True)
def _singular_values3(J: np.ndarray, out: np.ndarray) -> None:
    """Singular values of a 3 x 3 ``J``, descending, by one-sided (Hestenes) Jacobi."""
    U = J.copy()
    for _ in range(_MAX_SWEEPS):
        rotated = False
        for p, q in ((0, 1), (0, 2), (1, 2)):
            alpha = U[0, p] * U[0, p] + U[1, p] * U[1, p] + U[2, p] * U[2, p]
            beta = U[0, q] * U[0, q] + U[1, q] * U[1, q] + U[2, q] * U[2, q]
            gamma = U[0, p] * U[0, q] + U[1, p] * U[1, q] + U[2, p] * U[2, q]
            if gamma == 0.0 or abs(gamma) <= 1e-16 * math.sqrt(alpha * beta):
                continue
            zeta = (beta - alpha) / (2.0 * gamma)
            t = (1.0 if zeta >= 0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
            if t == 0.0:
                continue
            rotated = True
            c = 1.0 / math.sqrt(1.0 + t * t)
            s = c * t
            _rotate_columns(U, p, q, c, s)
        if not rotated:
            break
    for j in range(3):
        out[j] = math.sqrt(U[0, j] * U[0, j] + U[1, j] * U[1, j] + U[2, j] * U[2, j])
    for i, j in ((0, 1), (1, 2), (0, 1)):  # descending
        if out[i] < out[j]:
            out[i], out[j] = out[j], out[i]


@njit(cache=True)
def _cholesky_solve3(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> bool:
    """``x = A^-1 b`` for a symmetric positive definite 3 x 3 ``A`` by its Cholesky factor ``L L^T``;
    False where a pivot is not positive (a singular ``A``: the caller takes the pseudo-inverse)."""
    d0 = A[0, 0]
    if not d0 > 0.0:
        return False
    l00 = math.sqrt(d0)
    l10, l20 = A[1, 0] / l00, A[2, 0] / l00
    d1 = A[1, 1] - l10 * l10
    if not d1 > 0.0:
        return False
    l11 = math.sqrt(d1)
    l21 = (A[2, 1] - l20 * l10) / l11
    d2 = A[2, 2] - l20 * l20 - l21 * l21
    if not d2 > 0.0:
        return False
    l22 = math.sqrt(d2)
    y0 = b[0] / l00
    y1 = (b[1] - l10 * y0) / l11
    y2 = (b[2] - l20 * y0 - l21 * y1) / l22
    x[2] = y2 / l22
    x[1] = (y1 - l21 * x[2]) / l11
    x[0] = (y0 - l10 * x[1] - l20 * x[2]) / l00
    return True


@njit(cache=True)
def _pinv_solve3(A: np.ndarray, b: np.ndarray, x: np.ndarray) -> None:
    """``x = pinv(A) b`` for a symmetric positive semi-definite ``A`` (numpy's cut-off: 1e-15 of the largest)."""
    w = np.empty(3)
    V = np.empty((3, 3))
    _sym_eig3(A, w, V)
    cut = 1e-15 * abs(w[0])
    for a in range(3):
        x[a] = 0.0
    for j in range(3):
        if abs(w[j]) > cut:
            proj = (V[0, j] * b[0] + V[1, j] * b[1] + V[2, j] * b[2]) / w[j]
            for a in range(3):
                x[a] += proj * V[a, j]


@njit(cache=True)
def damped_grf(J: np.ndarray, tau: np.ndarray, mu: float) -> np.ndarray:
    """(4, 3) ``-J (J^T J + mu^2 I)^-1 tau`` per leg (N), NaN rows where J or tau is not finite.

    ``J`` (4, 3, 3) m/rad, ``tau`` (4, 3) N m (Eq. paper_damped_grf, the reference's sign)."""
    out = np.empty((4, 3))
    A = np.empty((3, 3))
    t = np.empty(3)
    x = np.empty(3)
    for i in range(4):
        Ji = J[i]
        ok = _row_finite(Ji)
        for a in range(3):
            t[a] = tau[i, a]
            ok = ok and math.isfinite(t[a])
        if not ok:
            for a in range(3):
                out[i, a] = np.nan
            continue
        for a in range(3):
            for b in range(3):
                A[a, b] = Ji[0, a] * Ji[0, b] + Ji[1, a] * Ji[1, b] + Ji[2, a] * Ji[2, b]
            A[a, a] += mu * mu
        if not _cholesky_solve3(A, t, x):
            _pinv_solve3(A, t, x)
        for a in range(3):
            out[i, a] = -(Ji[a, 0] * x[0] + Ji[a, 1] * x[1] + Ji[a, 2] * x[2])
    return out


@njit(cache=True)
def conditioning(J: np.ndarray) -> np.ndarray:
    """(4,) ``sigma_min / sigma_max`` of each leg's Jacobian (0 where sigma_max is 0, NaN if missing)."""
    kappa = np.empty(4)
    s = np.empty(3)
    for i in range(4):
        if not _row_finite(J[i]):
            kappa[i] = np.nan
            continue
        _singular_values3(J[i], s)
        kappa[i] = s[2] / s[0] if s[0] > 0 else 0.0
    return kappa


@njit(cache=True)
def support_plane(feet: np.ndarray, stance: np.ndarray, min_spread_m: float, cos_max: float):
    """(normal (3,), fitted) of the plane through the finite stance feet (``grf.support_plane_normal``)."""
    horizontal = np.array([0.0, 0.0, 1.0])
    n = 0
    c = np.zeros(3)
    use = np.zeros(4, np.bool_)
    for i in range(4):
        if stance[i] and math.isfinite(feet[i, 0]) and math.isfinite(feet[i, 1]) and math.isfinite(feet[i, 2]):
            use[i] = True
            n += 1
            for a in range(3):
                c[a] += feet[i, a]
    if n < 3:
        return horizontal, False
    for a in range(3):
        c[a] /= n
    S = np.zeros((3, 3))
    for i in range(4):
        if use[i]:
            for a in range(3):
                for b in range(3):
                    S[a, b] += (feet[i, a] - c[a]) * (feet[i, b] - c[b])
    w = np.empty(3)
    V = np.empty((3, 3))
    _sym_eig3(S, w, V)
    if math.sqrt(max(w[1], 0.0)) / math.sqrt(n) < max(min_spread_m, 1e-12):
        return horizontal, False
    nx, ny, nz = V[0, 2], V[1, 2], V[2, 2]
    norm = math.sqrt(nx * nx + ny * ny + nz * nz)
    if nz < 0:  # the upward one
        norm = -norm
    normal = np.array([nx / norm, ny / norm, nz / norm])
    if normal[2] < cos_max:
        return horizontal, False
    return normal, True


@njit(cache=True)
def rotation(quat: np.ndarray, R: np.ndarray) -> bool:
    """``R`` (3 x 3) of the base quaternion ``(x, y, z, w)``, normalised first (the formula of
    :func:`traversability.contacts.proprio.quat_xyzw_to_matrix`); False, ``R`` untouched, when an
    entry is not finite (a sample's quaternion is never zero: :class:`ProprioSample` refuses it)."""
    for k in range(4):
        if not math.isfinite(quat[k]):
            return False
    n = math.sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3])
    x, y, z, w = quat[0] / n, quat[1] / n, quat[2] / n, quat[3] / n
    R[0, 0], R[0, 1], R[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    R[1, 0], R[1, 1], R[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    R[2, 0], R[2, 1], R[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return True


@njit(cache=True)
def realised_state(
    quat: np.ndarray,
    pos: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    lin_vel: np.ndarray,
    ang_vel: np.ndarray,
    stamp: float,
    prev_v: np.ndarray,
    prev_stamp: float,
    has_prev: bool,
):
    """The realised-force option's inputs to RNEA (:mod:`traversability.contacts.grf_realised`):
    ``(status, v, a, q_pin)``.

    ``v`` (18,): pinocchio's free-flyer velocity, the base twist rotated into the base frame
    (``R^T v_odom``, ``R^T w_odom``, ``R`` of :func:`rotation`) then ``dq``; ``a`` (18,) its
    backward difference against ``prev_v`` at ``prev_stamp``; ``q_pin`` (19,) the base position,
    the normalised quaternion and ``q``. ``status``, in the reference's order of checks:
    ``REALISED_OK`` all three are set; ``REALISED_FORGET`` ``quat``, ``q`` or ``dq`` is not finite
    (nothing is set; the caller forgets its previous velocity); ``REALISED_NO_FORCE`` ``v`` is set
    but there is no force (no previous sample, ``v`` not finite, ``stamp`` not after
    ``prev_stamp``, or the base position not finite)."""
    v = np.empty(18)
    a = np.empty(18)
    q_pin = np.empty(19)
    R = np.empty((3, 3))
    ok = rotation(quat, R)
    for k in range(12):
        ok = ok and math.isfinite(q[k]) and math.isfinite(dq[k])
    if not ok:
        return REALISED_FORGET, v, a, q_pin
    v_ok = True
    for r in range(3):
        v[r] = R[0, r] * lin_vel[0] + R[1, r] * lin_vel[1] + R[2, r] * lin_vel[2]
        v[3 + r] = R[0, r] * ang_vel[0] + R[1, r] * ang_vel[1] + R[2, r] * ang_vel[2]
        v_ok = v_ok and math.isfinite(v[r]) and math.isfinite(v[3 + r])
    for k in range(12):
        v[6 + k] = dq[k]
    if not (has_prev and v_ok and stamp > prev_stamp):
        return REALISED_NO_FORCE, v, a, q_pin
    dt = stamp - prev_stamp
    for k in range(18):
        a[k] = (v[k] - prev_v[k]) / dt
    n = math.sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3])
    for k in range(3):
        if not math.isfinite(pos[k]):
            return REALISED_NO_FORCE, v, a, q_pin
        q_pin[k] = pos[k]
    for k in range(4):
        q_pin[3 + k] = quat[k] / n
    for k in range(12):
        q_pin[7 + k] = q[k]
    return REALISED_OK, v, a, q_pin


@njit(cache=True)
def split(force_base: np.ndarray, quat: np.ndarray, normal: np.ndarray):
    """(force_odom (4, 3), F_n (4,), F_t (4, 3), ||F_t|| (4,)): ``R F`` split along ``normal``,
    ``R`` the base orientation of quaternion ``quat`` (:func:`rotation`); NaN without a finite
    quaternion. The norm sums the squares left to right, as numpy's 3-element reduction does
    (``GrfEstimate.tangential_norm_n``), so it equals the norm of this ``F_t`` bit for bit."""
    R = np.empty((3, 3))
    rot_ok = rotation(quat, R)
    fo = np.empty((4, 3))
    fn = np.empty(4)
    ft = np.empty((4, 3))
    ftn = np.empty(4)
    for i in range(4):
        for a in range(3):
            if rot_ok:
                fo[i, a] = R[a, 0] * force_base[i, 0] + R[a, 1] * force_base[i, 1] + R[a, 2] * force_base[i, 2]
            else:
                fo[i, a] = np.nan
        fn[i] = fo[i, 0] * normal[0] + fo[i, 1] * normal[1] + fo[i, 2] * normal[2]
        for a in range(3):
            ft[i, a] = fo[i, a] - fn[i] * normal[a]
        ftn[i] = math.sqrt(ft[i, 0] * ft[i, 0] + ft[i, 1] * ft[i, 1] + ft[i, 2] * ft[i, 2])
    return fo, fn, ft, ftn


@njit(cache=True)
def estimate(
    J: np.ndarray,
    tau: np.ndarray,
    force_in: np.ndarray,
    use_tau: bool,
    feet: np.ndarray,
    stance: np.ndarray,
    has_stance: bool,
    quat: np.ndarray,
    mu: float,
    min_spread_m: float,
    cos_max: float,
):
    """One sample's estimate in one call: (force_base, force_odom, F_n, F_t, kappa, normal, fitted, ||F_t||).

    ``use_tau``: the force is the damped estimate from ``tau`` (4, 3), else ``force_in`` (4, 3);
    ``has_stance`` False: no stance is known, the plane is horizontal."""
    force = damped_grf(J, tau, mu) if use_tau else force_in.copy()
    kappa = conditioning(J)
    if has_stance:
        normal, fitted = support_plane(feet, stance, min_spread_m, cos_max)
    else:
        normal, fitted = np.array([0.0, 0.0, 1.0]), False
    fo, fn, ft, ftn = split(force, quat, normal)
    return force, fo, fn, ft, kappa, normal, fitted, ftn
