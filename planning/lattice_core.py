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
  obstacle term comes from :class:`LazyObstacleHeuristic`, whose Dijkstra from the goal is
  settled only as far as the search asks (as SMAC's), with the distances of the full one.

The search is resumable: :func:`search` runs until it needs the caller and returns a
code. ``YIELD_TIME`` (every 128 expansions, where the Python loop checks its time limit)
and ``YIELD_ANALYTIC`` (an analytic expansion is due; the caller tries the OMPL curve) leave
the popped state pending in ``state``; calling again resumes after that point.
``YIELD_GROW`` asks for a larger heap. Reeds-Shepp is not transcribed: the planner keeps
the Python loop for it.

Compiled with ``cache=True`` (the machine code is stored beside this file, so a new
process loads it instead of compiling); :func:`warm_up` compiles or loads it once per
process, which :class:`LatticePlanner` does at construction, outside ``plan_ms``.

The jitted functions stay in this one file although it is long: numba's cache checks only the
source file of the function it loads (its timestamp and size), not the modules of the jitted
functions it calls, so a helper split into another module could change while the cached
search that inlined it is still loaded (numba's developer notes, "Notes on Caching": cache
invalidation fails to recognise changes in symbols defined in a different file).
"""

from __future__ import annotations

import itertools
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
def _settle(
    cell: int,
    c: np.ndarray,
    dist: np.ndarray,
    done: np.ndarray,
    hf: np.ndarray,
    hs: np.ndarray,
    dstate: np.ndarray,
    dparams: np.ndarray,
) -> float:
    """The obstacle heuristic's Dijkstra, run on until coarse ``cell`` is settled; its distance.

    The Dijkstra of :func:`planning.heuristics.obstacle_heuristic` over the coarse grid
    (8-connected, from the goal): the edge u-v of a step of ``f hypot(dx, dy)`` cells weighs
    ``step (a + cost_penalty 0.5 (n_u + n_v)) + 1e-12``, the same floating-point expression as
    the sparse graph there, so the distances equal scipy's (each is the minimum over neighbours of
    ``dist(u) + w(u, v)``). It stops as soon as ``cell`` is popped (``cell = -1``: never) and resumes from its heap at
    the next call, so a search pays only for the cells whose distance is at most the largest it
    asks for; a cell the heap never reaches (blocked or cut off) is settled when the heap runs
    empty, at ``inf``. ``dstate``: heap size, cx, cy; ``dparams``: a (1 - retro), cost penalty,
    straight and diagonal step (cells); ``c``: the coarse normalised cost, ``inf`` where blocked.
    """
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
    c, dist, done, hf, hs = lz
    sh = dstate[D_SHIFT]  # f = 2 ** sh: shifts, not integer divisions, on this hot path
    cell = (ix >> sh) * dstate[D_CY] + (iy >> sh)
    if done[cell] or dstate[D_SIZE] == 0:  # settled already (the usual case): no call
        return dist[cell]
    return _settle(cell, c, dist, done, hf, hs, dstate, dparams)


@njit(cache=True)
def heuristic(
    ix: int,
    iy: int,
    h: int,
    lz: tuple,
    dstate: np.ndarray,
    dparams: np.ndarray,
    geo: np.ndarray,
    angles: np.ndarray,
    model: int,
) -> float:
    """A state's heuristic (cells); ``geo`` = origin x, y, resolution, goal x, y, yaw, radius^2, 1 - retro, rho;
    ``lz``, ``dstate``, ``dparams``: the obstacle heuristic's Dijkstra (:class:`LazyObstacleHeuristic`)."""
    ho = _obstacle_h(ix, iy, lz, dstate, dparams)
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
                hj = heuristic(jx, jy, jh, lz, dstate, dparams, geo, angles, model)
                if hj == np.inf:
                    continue
                g[j] = gj
                stamp[j] = gen
                par_s[j] = s
                par_k[j] = k - prim_ptr[h]
                turn_of[j] = turn[k]
                n = _push(hf, hs, n, gj + hj, j)
        stage = STAGE_NONE


class LazyObstacleHeuristic:
    """The obstacle heuristic's Dijkstra from one goal cell, settled as far as the searches ask (:func:`_settle`).

    ``coarse`` (cx, cy): the coarse normalised cost of :func:`planning.heuristics.coarse_cost`,
    ``inf`` where blocked; ``f`` its downsampling factor; ``goal`` the goal's coarse cell. ``f = 0``
    makes a heuristic that is 0 everywhere (``use_obstacle_heuristic: false``).
    """

    def __init__(self, coarse: np.ndarray, goal: tuple[int, int], a: float, cost_penalty: float, f: int) -> None:
        cx, cy = coarse.shape
        self.shape, self.goal, self.f = (cx, cy), (int(goal[0]), int(goal[1])), int(f)
        c = np.ascontiguousarray(coarse, dtype=np.float64).reshape(-1)
        dist = np.full(cx * cy, np.inf)
        done = np.zeros(cx * cy, np.bool_)
        cap = 8 * cx * cy + 1  # every settled cell pushes at most 8 neighbours
        hf, hs = np.empty(cap), np.empty(cap, np.int64)
        g0 = self.goal[0] * cy + self.goal[1]
        dist[g0], hf[0], hs[0] = 0.0, 0.0, g0
        self.arrays = (c, dist, done, hf, hs)
        if f not in (0, 1, 2, 4, 8):
            raise ValueError(f"the downsampling factor must be 0 (off) or a power of two up to 8, got {f}")
        self.dstate = np.array([1, cx, cy, max(f, 1).bit_length() - 1, int(f == 0)], np.int64)
        self.dparams = np.array([a, cost_penalty, f * 1.0, f * math.hypot(1.0, 1.0)])

    @classmethod
    def off(cls) -> "LazyObstacleHeuristic":
        """A heuristic that is 0 everywhere."""
        return cls(np.zeros((1, 1)), (0, 0), 1.0, 0.0, 0)

    def at(self, ix: int, iy: int) -> float:
        """The heuristic (cells) of fine cell (ix, iy), settling the Dijkstra as far as it needs."""
        return float(_obstacle_h(int(ix), int(iy), self.arrays, self.dstate, self.dparams))

    def settle_all(self) -> np.ndarray:
        """Run the Dijkstra to the end; every coarse cell's distance (cx, cy), ``inf`` where unreachable."""
        c, dist, done, hf, hs = self.arrays
        if self.f:
            _settle(-1, c, dist, done, hf, hs, self.dstate, self.dparams)
        return dist.reshape(self.shape)


class _WorkArrays:
    """Per-state search arrays (g, stamps, parents, turn), shared by the planners of a process.

    Zero-filled once, at the first planner for a map size (and written through, so the
    first plan does not pay the page faults: ~10 ms once per process and size); every plan
    takes a new ``gen`` and counts only entries stamped with it, so nothing is cleared
    between plans and a planner built per replan finds the pages already mapped.
    """

    def __init__(self, n: int) -> None:
        self.g = np.zeros(n)
        self.stamp = np.zeros(n, np.int32)
        self.closed = np.zeros(n, np.int32)
        self.par_s = np.zeros(n, np.int64)
        self.par_k = np.zeros(n, np.int32)
        self.turn_of = np.zeros(n, np.int8)
        for a in (self.g, self.stamp, self.closed, self.par_s, self.par_k, self.turn_of):
            a.fill(0)
        self.gen = 0
        self.hf = np.empty(4096)
        self.hs = np.empty(4096, np.int64)


_WORK: dict[int, _WorkArrays] = {}


def _work_arrays(n: int) -> _WorkArrays:
    if n not in _WORK:
        if len(_WORK) >= 4:  # a process plans on few map sizes; keep memory bounded
            _WORK.clear()
        _WORK[n] = _WorkArrays(n)
    return _WORK[n]


_FLAT: dict[int, tuple[list, dict[str, np.ndarray]]] = {}


def _flat_tables(tables: list) -> dict[str, np.ndarray]:
    """The move tables as the flat arrays the compiled search reads, once per table list
    (:mod:`planning.node_lattice` shares one list among the graphs of one map geometry, so
    replanning flattens it once). The search only reads them."""
    hit = _FLAT.get(id(tables))
    if hit is not None and hit[0] is tables:
        return hit[1]
    offs, coffs, off_ptr, prim_ptr = [], [], [0], [0]
    for t in tables:
        starts = t["starts"].tolist() + [len(t["offs"])]
        for a, b in itertools.pairwise(starts):
            offs.append(t["offs"][a:b])
            coffs.append(t["coffs"][a:b])
            off_ptr.append(off_ptr[-1] + b - a)
        prim_ptr.append(prim_ptr[-1] + len(t["lc"]))
    cat = np.concatenate
    flat = {
        "offs": cat(offs).astype(np.int64),
        "coffs": cat(coffs).astype(np.int64),
        "off_ptr": np.asarray(off_ptr, np.int64),
        "prim_ptr": np.asarray(prim_ptr, np.int64),
        "rot": cat([t["rot"] for t in tables]).astype(np.bool_),
        "a_lc": cat([t["a_lc"] for t in tables]).astype(np.float64),
        "cp_lc": cat([t["cp_lc"] for t in tables]).astype(np.float64),
        "fac": np.ascontiguousarray(
            np.stack([cat([t["fac"][p] for t in tables]) for p in (-1, 0, 1)]), dtype=np.float64
        ),
        "turn": np.asarray([v for t in tables for v in t["turn"]], np.int8),
        "pdx": np.asarray([v for t in tables for v in t["dx"]], np.int64),
        "pdy": np.asarray([v for t in tables for v in t["dy"]], np.int64),
        "phj": np.asarray([v for t in tables for v in t["hj"]], np.int64),
    }
    if len(_FLAT) >= 16:
        _FLAT.clear()
    _FLAT[id(tables)] = (tables, flat)  # the list is kept alive with its entry: its id stays unique
    return flat


class CompiledSearch:
    """The planner's tables as flat arrays, plus per-planner work arrays reused by every plan.

    ``tables``: the per-heading dicts of :class:`planning.lattice.LatticePlanner` (offsets,
    starts, rotation flags, cost terms, parent-turn factors, end cells and headings);
    ``stack``: the padded footprint stack (bins, nxp, nyp), bool; ``cpad``: the padded cell
    costs (nxp, nyp), ``inf`` where lethal (the flat cost stack of
    :class:`planning.node_lattice.LatticeGraph` is ``inf`` where ``stack``, else ``cpad``);
    ``shape``: (nx, ny) of the costmap.
    """

    def __init__(
        self,
        tables: list,
        stack: np.ndarray,
        cpad: np.ndarray,
        shape: tuple[int, int],
        pad: int,
        nyp: int,
        origin_xy: tuple[float, float],
        resolution_m: float,
        angles: tuple[float, ...],
        model: int,
        turning_radius_m: float,
    ) -> None:
        warm_up()
        H = len(tables)
        flat = _flat_tables(tables)
        self.offs, self.off_ptr, self.prim_ptr, self.rot = flat["offs"], flat["off_ptr"], flat["prim_ptr"], flat["rot"]
        self.coffs = flat["coffs"]
        self.a_lc, self.cp_lc, self.fac, self.turn = flat["a_lc"], flat["cp_lc"], flat["fac"], flat["turn"]
        self.pdx, self.pdy, self.phj = flat["pdx"], flat["pdy"], flat["phj"]

        self.stack = np.ascontiguousarray(stack, dtype=np.bool_).reshape(-1)
        self.stack.setflags(write=False)  # always the read-only type warm_up compiles (costmap stacks are)
        self.cpad = np.ascontiguousarray(cpad, dtype=np.float64).reshape(-1)
        self.shape, self.H, self.pad, self.nyp = shape, H, pad, nyp
        self.origin_xy, self.res = (float(origin_xy[0]), float(origin_xy[1])), float(resolution_m)
        self.angles = np.asarray(angles, np.float64)
        self.model, self.rho = int(model), float(turning_radius_m)
        self._work = _work_arrays(shape[0] * shape[1] * H)

    def run(
        self,
        hobs: LazyObstacleHeuristic,
        start: tuple[int, int, int],
        h0: float,
        goal: tuple[int, int, int],
        goal_lat: tuple[float, float, float],
        goal_exact: tuple[float, float],
        tol_cells2: float,
        cfg: object,
        time_up,
        analytic,
    ):  # type: ignore[no-untyped-def]
        """Search from lattice state ``start`` (ix, iy, h) to ``goal``; see :meth:`LatticePlanner.plan`.

        ``time_up()`` -> bool is asked every 128 expansions; ``analytic(ix, iy, h)`` -> (poses,
        cost cells) or None when an analytic expansion is due. Returns ``(code, s, g, poses,
        iterations, parent)`` with ``parent`` the chain ``{state: (parent state, parent heading,
        primitive)}`` ending at ``s`` (``timed_out`` is returned as the string code "time").
        """
        H, ny = self.H, self.shape[1]
        w = self._work
        w.gen += 1
        gen = w.gen
        self.g, self.stamp, self.closed, self.par_s, self.par_k, self.turn_of = (
            w.g,
            w.stamp,
            w.closed,
            w.par_s,
            w.par_k,
            w.turn_of,
        )
        self.hf, self.hs = w.hf, w.hs
        sx, sy, sh = start
        s0 = (sx * ny + sy) * H + sh
        self.g[s0], self.stamp[s0], self.par_s[s0], self.turn_of[s0] = 0.0, gen, -1, 0
        self.hf[0], self.hs[0] = h0, s0
        state = np.array([1, 0, 0, -1, STAGE_NONE, gen], np.int64)
        fstate = np.zeros(2)
        geo = np.array(
            [
                self.origin_xy[0],
                self.origin_xy[1],
                self.res,
                goal_lat[0],
                goal_lat[1],
                goal_lat[2],
                cfg.distance_heuristic_radius_m**2,
                1.0 - cfg.retrospective_penalty,
                self.rho,
            ]
        )
        dims = np.array(
            [
                self.shape[0],
                ny,
                H,
                self.pad,
                self.nyp,
                goal[0],
                goal[1],
                goal[2],
                cfg.goal_heading_tolerance_bins,
                cfg.max_iterations,
                int(cfg.use_analytic_expansion),
            ],
            np.int64,
        )
        params = np.array(
            [
                cfg.rotation_penalty,
                cfg.cost_penalty,
                tol_cells2 + 1e-9,
                cfg.analytic_expansion_ratio,
                cfg.analytic_expansion_max_length_m,
                goal_exact[0],
                goal_exact[1],
            ]
        )
        while True:
            code = search(
                state,
                fstate,
                self.hf,
                self.hs,
                self.g,
                self.stamp,
                self.closed,
                self.par_s,
                self.par_k,
                self.turn_of,
                self.stack,
                self.cpad,
                self.offs,
                self.coffs,
                self.off_ptr,
                self.prim_ptr,
                self.rot,
                self.a_lc,
                self.cp_lc,
                self.fac,
                self.turn,
                self.pdx,
                self.pdy,
                self.phj,
                hobs.arrays,
                hobs.dstate,
                hobs.dparams,
                geo,
                self.angles,
                self.model,
                dims,
                params,
            )
            s = int(state[S_PENDING])
            if code == YIELD_GROW:
                self.hf = w.hf = np.concatenate([self.hf, np.empty_like(self.hf)])
                self.hs = w.hs = np.concatenate([self.hs, np.empty_like(self.hs)])
                continue
            if code == YIELD_TIME:
                if time_up():
                    return "time", s, 0.0, None, int(state[S_ITER]), {}
                continue
            if code == YIELD_ANALYTIC:
                cell, h = divmod(s, H)
                shot = analytic(*divmod(cell, ny), h)
                if shot is None:
                    continue
                return GOAL, s, float(fstate[F_G]) + shot[1], shot[0], int(state[S_ITER]), self._chain(s)
            if code == GOAL:
                return GOAL, s, float(fstate[F_G]), None, int(state[S_ITER]), self._chain(s)
            return code, s, 0.0, None, int(state[S_ITER]), {}

    def _chain(self, s: int) -> dict[int, tuple[int, int, int]]:
        out = {}
        while self.par_s[s] >= 0:
            ps = int(self.par_s[s])
            out[s] = (ps, ps % self.H, int(self.par_k[s]))
            s = ps
        return out


def _readonly_bools(n: int) -> np.ndarray:
    a = np.zeros(n, np.bool_)
    a.setflags(write=False)
    return a


def warm_up() -> None:
    """Compile (or load from the cache) :func:`search` once for this process."""
    if getattr(warm_up, "done", False):
        return
    H, ny = 1, 1
    i64, f64 = np.int64, np.float64
    lazy = LazyObstacleHeuristic(np.zeros((1, 1)), (0, 0), 1.0, 1.0, 1)
    state = np.zeros(6, i64)
    state[S_GEN] = 1
    one = np.zeros(1, f64)
    search(
        state,
        np.zeros(2),
        np.zeros(4),
        np.zeros(4, i64),
        one.copy(),
        np.zeros(1, np.int32),
        np.zeros(1, np.int32),
        np.zeros(1, i64),
        np.zeros(1, np.int32),
        np.zeros(1, np.int8),
        _readonly_bools(1),  # the footprint stack: read-only, as CompiledSearch passes it
        one.copy(),
        np.zeros(1, i64),
        np.zeros(1, i64),
        np.zeros(2, i64),
        np.zeros(H + 1, i64),
        np.zeros(0, np.bool_),
        np.zeros(0),
        np.zeros(0),
        np.zeros((3, 0)),
        np.zeros(0, np.int8),
        np.zeros(0, i64),
        np.zeros(0, i64),
        np.zeros(0, i64),
        lazy.arrays,
        lazy.dstate,
        lazy.dparams,
        np.zeros(9),
        np.zeros(H),
        MODEL_DUBINS,
        np.array([1, ny, H, 0, 1, 0, 0, 0, 0, 10, 0], i64),
        np.zeros(7),
    )
    lazy.at(0, 0)
    lazy.settle_all()
    warm_up.done = True  # type: ignore[attr-defined]
