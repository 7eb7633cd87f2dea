"""The contact tracker's sensor path as numba kernels (:mod:`traversability.contacts.tracker_compiled`).

The tracker's queue of samples waiting for their flags (``pending``) and for the bounce
look-ahead (``flagged``) is one ring of absolute indices ``head <= split <= tail`` (flagged:
``[head, split)``, pending: ``[split, tail)``; slot ``k % capacity``), with each sample's arrays
in the ring arrays ``QS`` (stamp, planar speed), ``QJ``, ``QT``, ``QD``, ``QF``, ``QQ`` (and
read-only views of the last five, ``QJr``...``QQr``, which the estimate reads), and its raw flags
and bounce window in ``QR``, ``QB``. Each foot's ongoing stance rows are ``R[leg, :n]`` (n in
``I``, -1 in swing). A call that closes a stance returns at once with the closed feet in
``out_legs``/``out_n`` (their rows stay in ``R`` until the next call) and sets ``I[MORE]``;
:func:`tracker_resolve` then goes on. ``I[ROOM]`` says whether the arrays hold the next sample
(one more ring slot, one more row per resolvable sample); the caller grows them.

Every force is :func:`traversability.contacts.grf_kernels.estimate`'s. numba's cache checks only
a kernel's own file, and these kernels compile that estimate into themselves, so this file pins
the source of ``grf_kernels.py`` (:data:`GRF_KERNELS_SHA256`): when that file no longer matches
the pin, these kernels are compiled afresh in every process instead of loaded from a cache that
could hold the old estimate, and ``tests/traversability/test_tracker_compiled.py`` fails until the
pin is updated (which changes this file, and so its cache).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from numba import njit

from traversability.contacts import grf_kernels
from traversability.contacts.grf_kernels import estimate

#: sha256 of ``grf_kernels.py``'s source, the estimate these kernels were compiled against
GRF_KERNELS_SHA256 = "9ec6e48b631031b46365b44c18501ea8411379a6baaf6260dac51c79be9a9442"


def grf_kernels_sha256() -> str:
    """The sha256 of ``grf_kernels.py`` as it is now."""
    return hashlib.sha256(Path(grf_kernels.__file__).read_bytes()).hexdigest()


#: numba's on-disk cache only while the estimate is the one pinned
_CACHE = grf_kernels_sha256() == GRF_KERNELS_SHA256

#: indices into the tracker's int64 state ``I``
T_HEAD, T_SPLIT, T_TAIL, T_STARTED, T_MORE, T_FINAL, T_ROOM, T_ROWS, T_OBSERVED = 0, 1, 2, 3, 4, 5, 6, 7, 11
T_STATE_SIZE = 15
#: indices into the tracker's float64 settings ``P``
P_TOL, P_MAX_DELAY, P_BOUNCE, P_MU, P_MIN_SPREAD, P_COS_MAX = 0, 1, 2, 3, 4, 5
#: columns of a stance row (``outcome._record_from_rows``)
ROW_SIZE = 11


@njit(cache=_CACHE)
def _joint_power(tau: np.ndarray, dq: np.ndarray) -> float:
    """``sum |tau dq|`` (W; ``tau`` per leg (4, 3), ``dq`` (12,)) in numpy's pairwise order for 12
    entries (``np.add.reduce``: eight partial sums paired, then the last four added in turn); NaN if
    an entry is not finite and the sum is not (the tracker's rule)."""
    p = np.empty(12)
    finite = True
    for k in range(12):
        p[k] = abs(tau[k // 3, k % 3] * dq[k])
        finite = finite and math.isfinite(p[k])
    total = ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]))
    for k in range(8, 12):
        total += p[k]
    if math.isfinite(total) or finite:
        return total
    return np.nan


@njit(cache=_CACHE)
def _advance(I, R, in_stance, stand_z, out_legs, out_n, stamp, speed, tau, dq, feet, state, fn, ftn, kappa) -> int:
    """``ContactTracker._advance`` without the realised force: extend, open and close the stances
    with the sample's ``state``; the number of closed stances whose touchdown was seen."""
    first = I[T_STARTED] == 0
    I[T_STARTED] = 1
    power = _joint_power(tau, dq)
    closed = 0
    for leg in range(4):
        was, now = in_stance[leg], state[leg]
        if not was and not now:
            continue
        if not was and now:  # at the very first sample the touchdown itself was not seen
            I[T_ROWS + leg] = 0
            I[T_OBSERVED + leg] = 0 if first else 1
        n = I[T_ROWS + leg]
        row = R[leg, n]
        row[0] = stamp
        row[1], row[2], row[3] = feet[leg, 0], feet[leg, 1], feet[leg, 2]
        row[4], row[5], row[6] = fn[leg], ftn[leg], kappa[leg]
        row[7], row[8], row[9], row[10] = power, speed, np.nan, np.nan
        I[T_ROWS + leg] = n + 1
        if was and not now:
            if I[T_OBSERVED + leg] != 0:
                out_legs[closed] = leg
                out_n[closed] = n + 1
                closed += 1
            I[T_ROWS + leg] = -1
    for leg in range(4):  # each stance foot's finite height is its standing height
        if state[leg] and math.isfinite(feet[leg, 2]):
            stand_z[leg] = feet[leg, 2]
    for leg in range(4):
        in_stance[leg] = state[leg]
    return closed


@njit(cache=_CACHE)
def _set_room(I, R, QS) -> None:
    """``I[ROOM]``: the ring has a free slot and every foot's rows room for all queued samples + 1."""
    queued = I[T_TAIL] - I[T_HEAD]
    rows = 0
    for leg in range(4):
        rows = max(rows, I[T_ROWS + leg])
    I[T_ROOM] = 1 if queued + 1 < QS.shape[0] and rows + queued + 1 < R.shape[1] else 0


@njit(cache=_CACHE)
def _resolve(I, P, R, in_stance, stand_z, out_legs, out_n, QS, QR, QB, QJr, QTr, QDr, QFr, QQr) -> int:
    """``ContactTracker._resolve_flagged`` (``final`` from ``I``), up to the first sample that closes a stance."""
    cap = QS.shape[0]
    tol = P[P_TOL]
    final = I[T_FINAL] != 0
    state = np.empty(4, np.bool_)
    ahead = np.empty(4, np.bool_)
    no_force = np.zeros((4, 3))
    while I[T_HEAD] < I[T_SPLIT]:
        h = I[T_HEAD] % cap
        last = (I[T_SPLIT] - 1) % cap
        if not (final or QS[last, 0] >= QS[h, 0] + QB[h] - tol):
            break
        I[T_HEAD] += 1
        bounce = QB[h]
        unloads = False
        for leg in range(4):
            state[leg] = QR[h, leg]
            unloads = unloads or (in_stance[leg] and not QR[h, leg])
        if bounce > 0 and unloads:  # a foot in stance that the flags unload: a bounce if it loads again soon
            seen = False
            for leg in range(4):
                ahead[leg] = False
            for j in range(I[T_HEAD], I[T_SPLIT]):
                jj = j % cap
                if QS[jj, 0] <= QS[h, 0] + bounce + tol:
                    seen = True
                    for leg in range(4):
                        ahead[leg] = ahead[leg] or QR[jj, leg]
            if seen:
                for leg in range(4):
                    state[leg] = state[leg] or (in_stance[leg] and not QR[h, leg] and ahead[leg])
        # the read-only views: the argument types of the tracker's Python calls, whose compiled
        # estimate (loaded by grf.load_compiled_grf) is then reused, not compiled again
        _, _, fn, _, kappa, _, _, ftn = estimate(
            QJr[h], QTr[h], no_force, True, QFr[h], state, True, QQr[h], P[P_MU], P[P_MIN_SPREAD], P[P_COS_MAX]
        )
        closed = _advance(
            I,
            R,
            in_stance,
            stand_z,
            out_legs,
            out_n,
            QS[h, 0],
            QS[h, 1],
            QTr[h],
            QDr[h],
            QFr[h],
            state,
            fn,
            ftn,
            kappa,
        )
        if closed > 0:
            I[T_MORE] = 1
            return closed
    I[T_MORE] = 0
    return 0


@njit(cache=_CACHE)
def _resolved(I, P, R, in_stance, stand_z, out_legs, out_n, QS, QR, QB, QJr, QTr, QDr, QFr, QQr) -> int:
    """:func:`_resolve`, then ``I[ROOM]`` for the next call; the number of closed stances."""
    closed = _resolve(I, P, R, in_stance, stand_z, out_legs, out_n, QS, QR, QB, QJr, QTr, QDr, QFr, QQr)
    _set_room(I, R, QS)
    return closed


@njit(cache=_CACHE)
def _keep_last_flags(I, QR, in_stance, s) -> None:
    """Ring slot ``s`` (the first waiting sample) takes the raw flags of the newest flagged sample,
    or the stance state when none is flagged."""
    if I[T_SPLIT] > I[T_HEAD]:
        prev = (I[T_SPLIT] - 1) % QR.shape[0]
        for leg in range(4):
            QR[s, leg] = QR[prev, leg]
    else:
        for leg in range(4):
            QR[s, leg] = in_stance[leg]


@njit(cache=_CACHE)
def _give_flags(I, P, QS, QR, QB, in_stance, flags, t_c, bounce) -> None:
    """The waiting samples up to the instant ``t_c`` (and any beyond ``max_sensor_delay_samples``)
    become flagged: those at ``t_c`` take ``flags``, older ones, which had no report, keep the last
    flags; each with the bounce window ``bounce`` (s)."""
    cap = QS.shape[0]
    tol = P[P_TOL]
    while I[T_SPLIT] < I[T_TAIL]:
        s = I[T_SPLIT] % cap
        if not (QS[s, 0] <= t_c + tol or I[T_TAIL] - I[T_SPLIT] > P[P_MAX_DELAY]):
            break
        if QS[s, 0] >= t_c - tol:
            for leg in range(4):
                QR[s, leg] = flags[leg]
        else:
            _keep_last_flags(I, QR, in_stance, s)
        QB[s] = bounce
        I[T_SPLIT] += 1


@njit(cache=_CACHE)
def tracker_sensor(
    I,
    P,
    R,
    in_stance,
    stand_z,
    out_legs,
    out_n,
    QS,
    QJ,
    QT,
    QD,
    QF,
    QQ,
    QR,
    QB,
    QJr,
    QTr,
    QDr,
    QFr,
    QQr,
    F,
    stamp,
    speed,
    J,
    tau,
    dq,
    feet,
    quat,
    t_c,
    flags,
    has_force,
) -> int:
    """One sample with sensor flags (``ContactTracker.update``'s sensor branch): queue it, give the
    waiting samples the flags of their instant ``t_c`` (``F[0]``: the newest instant resolved so
    far), resolve; the number of closed stances (:func:`_resolve`)."""
    cap = QS.shape[0]
    k = I[T_TAIL] % cap
    QS[k, 0], QS[k, 1] = stamp, speed
    for leg in range(4):  # plain loops: the slice assignments' broadcasting code took seconds to compile
        for a in range(3):
            QT[k, leg, a] = tau[3 * leg + a]
            QD[k, 3 * leg + a] = dq[3 * leg + a]
            QF[k, leg, a] = feet[leg, a]
            for b in range(3):
                QJ[k, leg, a, b] = J[leg, a, b]
        QQ[k, leg] = quat[leg]
    I[T_TAIL] += 1
    tol = P[P_TOL]
    if t_c <= F[0] + tol:  # a repeated report (sensor warming up): nothing new
        I[T_MORE] = 0
        _set_room(I, R, QS)
        return 0
    F[0] = t_c
    # raw sensor flags (they come with the force) are debounced; other flags are final
    _give_flags(I, P, QS, QR, QB, in_stance, flags, t_c, P[P_BOUNCE] if has_force else 0.0)
    I[T_FINAL] = 0
    return _resolved(I, P, R, in_stance, stand_z, out_legs, out_n, QS, QR, QB, QJr, QTr, QDr, QFr, QQr)


@njit(cache=_CACHE)
def tracker_resolve(
    I, P, R, in_stance, stand_z, out_legs, out_n, QS, QJ, QT, QD, QF, QQ, QR, QB, QJr, QTr, QDr, QFr, QQr, flush
) -> int:
    """Go on resolving after a call that returned at a closed stance; with ``flush`` (the sensor
    stopped reporting), every waiting sample first keeps the last flags and all are resolved."""
    if flush:  # flags of no instant: every waiting sample keeps the last ones, with no bounce window
        _give_flags(I, P, QS, QR, QB, in_stance, in_stance, np.inf, 0.0)
        I[T_FINAL] = 1
    return _resolved(I, P, R, in_stance, stand_z, out_legs, out_n, QS, QR, QB, QJr, QTr, QDr, QFr, QQr)


@njit(cache=_CACHE)
def tracker_advance(
    I, P, R, in_stance, stand_z, out_legs, out_n, QS, stamp, speed, tau, dq, feet, state, fn, ftn, kappa
) -> int:
    """A sample whose stance ``state`` and estimate (``fn``, ``ftn``, ``kappa``) the torque rule gave
    (``tau`` per leg, (4, 3))."""
    closed = _advance(I, R, in_stance, stand_z, out_legs, out_n, stamp, speed, tau, dq, feet, state, fn, ftn, kappa)
    I[T_MORE] = 0
    _set_room(I, R, QS)
    return closed
