"""The Python side of the compiled lattice search: what :mod:`planning.lattice_core`'s kernels read.

* :class:`LazyObstacleHeuristic`: the obstacle heuristic's Dijkstra state (coarse costs, distances,
  heap) that :func:`planning.lattice_core._settle` advances as far as a search asks;
* :class:`CompiledSearch`: a planner's move tables as flat arrays (built once per table list,
  :func:`_flat_tables`), its work arrays (shared per map size, :func:`_work_arrays`) and the loop
  that runs :func:`planning.lattice_core.search` and answers its yields (time limit, analytic
  expansion, a larger heap);
* :func:`warm_up`: compiles or loads the kernels once per process, which
  :class:`planning.lattice.LatticePlanner` does at construction, outside ``plan_ms``.

Kept apart from the kernels so that file holds only jitted code (numba's cache checks only a
kernel's own file, so every function a kernel calls stays there).
"""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np

from planning.lattice_core import (
    F_G,
    GOAL,
    MODEL_DUBINS,
    S_GEN,
    S_ITER,
    S_PENDING,
    STAGE_NONE,
    YIELD_ANALYTIC,
    YIELD_GROW,
    YIELD_TIME,
    _obstacle_h,
    _settle,
    search,
)


class LazyObstacleHeuristic:
    """The obstacle heuristic's Dijkstra from one goal cell, settled as far as the searches ask (:func:`_settle`).

    ``coarse`` (cx, cy): the coarse normalised cost of :func:`planning.heuristics.coarse_cost`,
    ``inf`` where blocked; ``f`` its downsampling factor; ``goal`` the goal's coarse cell. ``f = 0``
    makes a heuristic that is 0 everywhere (``use_obstacle_heuristic: false``).
    """

    def __init__(self, coarse: np.ndarray, goal: tuple[int, int], a: float, cost_penalty: float, f: int) -> None:
        if f not in (0, 1, 2, 4, 8):
            raise ValueError(f"the downsampling factor must be 0 (off) or a power of two up to 8, got {f}")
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
        if self.f:
            _settle(-1, self.arrays, self.dstate, self.dparams)
        return self.arrays[1].reshape(self.shape)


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


@functools.cache
def warm_up() -> None:
    """Compile (or load from the cache) :func:`search` once for this process."""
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
