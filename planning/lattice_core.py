"""Compiled inner loop of the state-lattice A* (numba): arrays in, arrays out.

:meth:`planning.lattice.LatticePlanner.plan` is the specification; this module runs the
same search (same primitive costs, heuristic, expansion order and tie-breaking by
``(f, state id)``) over flat arrays, so a compiled loop expands states at C speed:

* a primitive's cost is ``rotation_penalty (1 + cost_penalty m)`` for rotations and
  ``L (1 - retro) + cost_penalty L m`` otherwise, times the parent-turn factor, with ``m``
  the maximum of the padded cost stack over its precomputed sample offsets (``inf`` where
  lethal), as in :meth:`LatticePlanner.successors`;
* the heuristic is ``max(obstacle, (1 - retro) d / resolution)``, ``d`` the Dubins length
  (a transcription of OMPL's ``DubinsStateSpace::distance``, forward only), the Euclidean
  distance (SE2), or the Euclidean distance beyond ``distance_heuristic_radius_m``; the
  obstacle term comes from :func:`_settle` (driven by
  :class:`planning.compiled_search.LazyObstacleHeuristic`), whose Dijkstra from the goal is
  settled only as far as the search asks (as SMAC's), with the distances of the full one.

The search is resumable: :func:`search` runs until it needs the caller and returns a
code. ``YIELD_TIME`` (every 128 expansions, where the Python loop checks its time limit)
and ``YIELD_ANALYTIC`` (an analytic expansion is due; the caller tries the OMPL curve) leave
the popped state pending in ``state``; calling again resumes after that point.
``YIELD_GROW`` asks for a larger heap. Reeds-Shepp is not transcribed: the planner keeps
the Python loop for it.

Only jitted code lives here, compiled with ``cache=True`` (machine code stored beside this
file); the Python side that feeds it (flat move tables, work arrays, the run loop, the lazy
heuristic's state, the warm-up) is :mod:`planning.compiled_search`. Every jitted function
:func:`search` calls stays in this file: numba's cache checks only the loaded function's own
source file, so a helper in another module could change under a stale cached search (numba's
"Notes on Caching").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: return codes of :func:`search`
GOAL, EXHAUSTED, ITERATION_LIMIT, YIELD_TIME, YIELD_ANALYTIC, YIELD_GROW = 0, 1, 2, 3, 4, 5
#: distance-heuristic models understood by the core
MODEL_NONE, MODEL_DUBINS, MODEL_SE2 = 0, 1, 2
#: layout of the int64 ``state`` vector
S_SIZE, S_ITER, S_COUNTDOWN, S_PENDING, S_STAGE, S_GEN = 0, 1, 2, 3, 4, 5
#: layout of the int64 ``dstate`` vector of the obstacle heuristic's Dijkstra: heap size, coarse shape, factor
D_SIZE, D_CX, D_CY, D_SHIFT, D_OFF = 0, 1, 2, 3, 4
#: layout of the float64 ``fstate`` vector: popped f and g of the pending state
F_F, F_G = 0, 1
#: stages of a pending state
STAGE_NONE, STAGE_ANALYTIC, STAGE_SUCCESSORS = 0, 1, 2

_TWOPI = 2.0 * math.pi
_DUBINS_EPS = 1e-6
_DUBINS_ZERO = -1e-7
_BIG = 1.7976931348623157e308  # OMPL's "no path" length (std::numeric_limits<double>::max())


@njit(cache=True)
def _mod2pi(x: float) -> float:
    if x < 0 and x > _DUBINS_ZERO:
        return 0.0
    xm = x - _TWOPI * math.floor(x / _TWOPI)
    if _TWOPI - xm < 0.5 * _DUBINS_EPS:
        xm = 0.0
    return xm


@njit(cache=True)
def _dubins_length(d: float, alpha: float, beta: float) -> float:
    """Normalised length of the shortest Dubins path (OMPL's ``dubins(d, alpha, beta)``)."""
    if d < _DUBINS_EPS and abs(alpha - beta) < _DUBINS_EPS:
        return 0.0 + d + 0.0
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    best = 0.0 + _BIG + 0.0
    # LSL
    tmp = 2.0 + d * d - 2.0 * (ca * cb + sa * sb - d * (sa - sb))
    if tmp >= _DUBINS_ZERO:
        theta = math.atan2(cb - ca, d + sa - sb)
        ln = _mod2pi(-alpha + theta) + math.sqrt(max(tmp, 0.0)) + _mod2pi(beta - theta)
        best = min(best, ln)
    # RSR
    tmp = 2.0 + d * d - 2.0 * (ca * cb + sa * sb - d * (sb - sa))
    if tmp >= _DUBINS_ZERO:
        theta = math.atan2(ca - cb, d - sa + sb)
        ln = _mod2pi(alpha - theta) + math.sqrt(max(tmp, 0.0)) + _mod2pi(-beta + theta)
        best = min(best, ln)
    # RSL
    tmp = d * d - 2.0 + 2.0 * (ca * cb + sa * sb - d * (sa + sb))
    if tmp >= _DUBINS_ZERO:
        p = math.sqrt(max(tmp, 0.0))
        theta = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        ln = _mod2pi(alpha - theta) + p + _mod2pi(beta - theta)
        best = min(best, ln)
    # LSR
    tmp = -2.0 + d * d + 2.0 * (ca * cb + sa * sb + d * (sa + sb))
    if tmp >= _DUBINS_ZERO:
        p = math.sqrt(max(tmp, 0.0))
        theta = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        ln = _mod2pi(-alpha + theta) + p + _mod2pi(-beta + theta)
        best = min(best, ln)
    # RLR
    tmp = 0.125 * (6.0 - d * d + 2.0 * (ca * cb + sa * sb + d * (sa - sb)))
    if abs(tmp) < 1.0:
        p = _TWOPI - math.acos(tmp)
        theta = math.atan2(ca - cb, d - sa + sb)
        t = _mod2pi(alpha - theta + 0.5 * p)
        q = _mod2pi(alpha - beta - t + p)
        ln = t + p + q
        best = min(best, ln)
    # LRL
    tmp = 0.125 * (6.0 - d * d + 2.0 * (ca * cb + sa * sb - d * (sa - sb)))
    if abs(tmp) < 1.0:
        p = _TWOPI - math.acos(tmp)
        theta = math.atan2(-ca + cb, d + sa - sb)
        t = _mod2pi(-alpha + theta + 0.5 * p)
        q = _mod2pi(beta - alpha - t + p)
        ln = t + p + q
        best = min(best, ln)
    return best


@njit(cache=True)
def dubins_distance(x1: float, y1: float, th1: float, x2: float, y2: float, th2: float, rho: float) -> float:
    """Forward-only Dubins curve length (m) between two poses, turning radius ``rho`` (OMPL's)."""
    dx, dy = x2 - x1, y2 - y1
    d = math.sqrt(dx * dx + dy * dy) / rho
    th = math.atan2(dy, dx)
    return rho * _dubins_length(d, _mod2pi(th1 - th), _mod2pi(th2 - th))


@njit(cache=True)
def _less(fa: float, sa: int, fb: float, sb: int) -> bool:
    return fa < fb or (fa == fb and sa < sb)


@njit(cache=True)
def _push(hf: np.ndarray, hs: np.ndarray, n: int, f: float, s: int) -> int:
    i = n
    while i > 0:
        par = (i - 1) >> 1
        if _less(f, s, hf[par], hs[par]):
            hf[i], hs[i] = hf[par], hs[par]
            i = par
        else:
            break
    hf[i], hs[i] = f, s
    return n + 1


@njit(cache=True)
def _pop(hf: np.ndarray, hs: np.ndarray, n: int) -> int:
    """Remove the root (the caller read it); returns the new size."""
    n -= 1
    if n == 0:
        return 0
    f, s = hf[n], hs[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and _less(hf[c + 1], hs[c + 1], hf[c], hs[c]):
            c += 1
        if _less(hf[c], hs[c], f, s):
            hf[i], hs[i] = hf[c], hs[c]
            i = c
        else:
            break
    hf[i], hs[i] = f, s
    return n


@njit(cache=True)
def _settle(cell: int, lz: tuple, dstate: np.ndarray, dparams: np.ndarray) -> float:
    """The obstacle heuristic's Dijkstra, run on until coarse ``cell`` is popped (-1: to the end); its distance.

    The Dijkstra of :func:`planning.heuristics.obstacle_heuristic` (8-connected, from the goal;
    edge u-v of a ``f hypot(dx, dy)`` step: ``step (a + cost_penalty 0.5 (n_u + n_v)) + 1e-12``,
    the sparse graph's expression, so the distances equal scipy's), resumed from its heap at the
    next call; a cell the heap never reaches is ``inf`` once it runs empty. ``lz``: coarse cost
    (``inf`` blocked), distances, settled flags, heap keys and cells; ``dstate``: heap size, cx,
    cy; ``dparams``: a (1 - retro), cost penalty, straight and diagonal step (cells).
    """
    c, dist, done, hf, hs = lz
    n, cx, cy = dstate[D_SIZE], dstate[D_CX], dstate[D_CY]
    a, cost_penalty, straight, diagonal = dparams[0], dparams[1], dparams[2], dparams[3]
    while n > 0 and (cell < 0 or not done[cell]):
        d, u = hf[0], hs[0]
        n = _pop(hf, hs, n)
        if done[u]:
            continue
        done[u] = True
        cu = c[u]
        if cu == np.inf:
            continue
        ux, uy = u // cy, u % cy
        for ddx in range(-1, 2):
            vx = ux + ddx
            if vx < 0 or vx >= cx:
                continue
            for ddy in range(-1, 2):
                vy = uy + ddy
                if vy < 0 or vy >= cy or (ddx == 0 and ddy == 0):
                    continue
                v = vx * cy + vy
                cv = c[v]
                if done[v] or cv == np.inf:
                    continue
                step = diagonal if ddx != 0 and ddy != 0 else straight
                dv = d + (step * (a + cost_penalty * 0.5 * (cu + cv)) + 1e-12)
                if dv < dist[v]:
                    dist[v] = dv
                    n = _push(hf, hs, n, dv, v)
    dstate[D_SIZE] = n
    return dist[cell] if cell >= 0 else 0.0


@njit(cache=True, inline="always")
def _obstacle_h(ix: int, iy: int, lz: tuple, dstate: np.ndarray, dparams: np.ndarray) -> float:
    """The obstacle heuristic of fine cell (ix, iy): its coarse cell's settled distance (0 when off)."""
    if dstate[D_OFF]:
        return 0.0
    dist, done = lz[1], lz[2]
    sh = dstate[D_SHIFT]  # f = 2 ** sh: shifts, not integer divisions, on this hot path
    cell = (ix >> sh) * dstate[D_CY] + (iy >> sh)
    if done[cell] or dstate[D_SIZE] == 0:  # settled already (the usual case): no call
        return dist[cell]
    return _settle(cell, lz, dstate, dparams)


@njit(cache=True)
def heuristic(ix: int, iy: int, h: int, ho: float, geo: np.ndarray, angles: np.ndarray, model: int) -> float:
    """A state's heuristic (cells): the larger of its obstacle term ``ho`` (:func:`_obstacle_h`) and the
    distance term; ``geo`` = origin x, y, resolution, goal x, y, yaw, radius^2, 1 - retro, rho."""
    res = geo[2]
    x = geo[0] + (ix + 0.5) * res
    y = geo[1] + (iy + 0.5) * res
    d2 = (x - geo[3]) ** 2 + (y - geo[4]) ** 2
    if model == MODEL_DUBINS and d2 <= geo[6]:
        hd = dubins_distance(x, y, angles[h], geo[3], geo[4], geo[5], geo[8])
    elif model == MODEL_SE2 and d2 <= geo[6]:
        hd = math.hypot(geo[3] - x, geo[4] - y)
    else:
        hd = math.sqrt(d2)
    v = geo[7] * hd / res
    return max(ho, v)


@njit(cache=True)
def search(
    state: np.ndarray,
    fstate: np.ndarray,
    hf: np.ndarray,
    hs: np.ndarray,
    g: np.ndarray,
    stamp: np.ndarray,
    closed: np.ndarray,
    par_s: np.ndarray,
    par_k: np.ndarray,
    turn_of: np.ndarray,
    stack: np.ndarray,
    cpad: np.ndarray,
    offs: np.ndarray,
    coffs: np.ndarray,
    off_ptr: np.ndarray,
    prim_ptr: np.ndarray,
    rot: np.ndarray,
    a_lc: np.ndarray,
    cp_lc: np.ndarray,
    fac: np.ndarray,
    turn: np.ndarray,
    pdx: np.ndarray,
    pdy: np.ndarray,
    phj: np.ndarray,
    lz: tuple,
    dstate: np.ndarray,
    dparams: np.ndarray,
    geo: np.ndarray,
    angles: np.ndarray,
    model: int,
    dims: np.ndarray,
    params: np.ndarray,
) -> int:
    """Run (or resume) the A*; returns a code (module constants). See the module docstring.

    ``dims``: nx, ny, H, pad, nyp, goal ix, iy, heading, heading tolerance, max iterations,
    use analytic expansion. ``params``: rotation penalty, cost penalty, goal tolerance^2
    (cells^2, + 1e-9), analytic ratio, analytic max length (m), goal x, y (exact, m).
    ``stamp == gen`` marks valid entries of ``g``, ``par_*``, ``turn_of``; ``closed == gen``
    closed states. On ``GOAL`` the state id and g are in ``state[S_PENDING]`` and
    ``fstate[F_G]``.
    """
    ny, H, pad, nyp = dims[1], dims[2], dims[3], dims[4]
    gx, gy, gh, tol_h, max_iter, use_analytic = dims[5], dims[6], dims[7], dims[8], dims[9], dims[10]
    rot_pen, cost_pen, tol2, ratio, max_len = params[0], params[1], params[2], params[3], params[4]
    goal_x, goal_y = params[5], params[6]
    gen = state[S_GEN]
    n = state[S_SIZE]
    iterations = state[S_ITER]
    countdown = state[S_COUNTDOWN]
    cap = hf.shape[0]
    max_succ = 0
    for hh in range(H):
        max_succ = max(max_succ, prim_ptr[hh + 1] - prim_ptr[hh])
    stage = state[S_STAGE]
    s = state[S_PENDING]
    f = fstate[F_F]
    gs = fstate[F_G]
    while True:
        if stage == STAGE_NONE:
            if n + max_succ > cap:
                state[S_SIZE], state[S_ITER], state[S_COUNTDOWN] = n, iterations, countdown
                state[S_STAGE] = STAGE_NONE
                return YIELD_GROW
            if n == 0:
                state[S_SIZE], state[S_ITER] = n, iterations
                return EXHAUSTED
            f, s = hf[0], hs[0]
            n = _pop(hf, hs, n)
            if closed[s] == gen:
                continue
            closed[s] = gen
            iterations += 1
            gs = g[s]
            h = s % H
            cell = s // H
            ix, iy = cell // ny, cell % ny
            dh = abs(h - gh) % H
            if (ix - gx) ** 2 + (iy - gy) ** 2 <= tol2 and min(dh, H - dh) <= tol_h:
                state[S_SIZE], state[S_ITER], state[S_PENDING] = n, iterations, s
                fstate[F_G] = gs
                return GOAL
            if iterations >= max_iter:
                state[S_SIZE], state[S_ITER] = n, iterations
                return ITERATION_LIMIT
            stage = STAGE_ANALYTIC
            if (iterations & 127) == 0:
                state[S_SIZE], state[S_ITER], state[S_COUNTDOWN] = n, iterations, countdown
                state[S_PENDING], state[S_STAGE] = s, stage
                fstate[F_F], fstate[F_G] = f, gs
                return YIELD_TIME
        h = s % H
        cell = s // H
        ix, iy = cell // ny, cell % ny
        if stage == STAGE_ANALYTIC:
            stage = STAGE_SUCCESSORS
            if use_analytic:
                countdown -= 1
                if countdown <= 0:
                    hnode = f - gs
                    countdown = int(max(ratio, hnode / ratio))
                    px = geo[0] + (ix + 0.5) * geo[2]
                    py = geo[1] + (iy + 0.5) * geo[2]
                    if math.hypot(px - goal_x, py - goal_y) <= max_len:
                        state[S_SIZE], state[S_ITER], state[S_COUNTDOWN] = n, iterations, countdown
                        state[S_PENDING], state[S_STAGE] = s, stage
                        fstate[F_F], fstate[F_G] = f, gs
                        return YIELD_ANALYTIC
        # successors of s (LatticePlanner.successors), relaxed in primitive order
        base = (ix + pad) * nyp + (iy + pad)
        pt = turn_of[s] + 1
        for k in range(prim_ptr[h], prim_ptr[h + 1]):
            m = -np.inf
            for o in range(off_ptr[k], off_ptr[k + 1]):
                # the flat cost stack's entry: inf where the footprint is lethal, else the cell's cost
                v = np.inf if stack[offs[o] + base] else cpad[coffs[o] + base]
                if v > m or math.isnan(v):
                    m = v
            if m == np.inf:  # the footprint is lethal somewhere (a cost_penalty of 0 would make 0 * inf NaN)
                continue
            if rot[k]:
                c = rot_pen * (1.0 + cost_pen * m) * fac[pt, k]
            else:
                c = (a_lc[k] + cp_lc[k] * m) * fac[pt, k]
            if c == np.inf:
                continue
            jx, jy, jh = ix + pdx[k], iy + pdy[k], phj[k]
            j = (jx * ny + jy) * H + jh
            if closed[j] == gen:
                continue
            gj = gs + c
            if stamp[j] != gen or gj < g[j]:
                hj = heuristic(jx, jy, jh, _obstacle_h(jx, jy, lz, dstate, dparams), geo, angles, model)
                if hj == np.inf:
                    continue
                g[j] = gj
                stamp[j] = gen
                par_s[j] = s
                par_k[j] = k - prim_ptr[h]
                turn_of[j] = turn[k]
                n = _push(hf, hs, n, gj + hj, j)
        stage = STAGE_NONE
