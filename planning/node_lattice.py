"""The lattice graph of the state-lattice planner (SMAC's ``node_lattice.cpp``): nodes and their moves.

A node is (cell, heading index); its pose is the cell centre and the heading's angle. The
primitives of a heading are densified once, and their sample cells precomputed as flat
offsets into a padded ``(footprint bins, nx, ny)`` cost stack whose lethal entries are
``inf`` (the footprint check of :meth:`planning.costmap.Costmap.footprint_lethal_stack`,
SMAC's collision checker), so one numpy gather and one ``maximum.reduceat`` cost all of a
node's moves. Traversal costs follow SMAC (see :mod:`planning.lattice`).

The stack's value at flat index ``i`` is ``inf`` where the footprint stack is set and the
padded cell cost at ``i``'s cell otherwise; the compiled search reads those two arrays
(the bool stack and the (nx, ny) padded costs, through each sample's cell offset) instead
of the (bins x cells) float stack, which only the Python reference builds
(:attr:`LatticeGraph._cf`, when first read): replanning builds a graph per costmap, and
writing that stack was most of a graph's construction.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from common.angles import wrap_angle
from planning.costmap import Costmap
from planning.primitives import MotionPrimitives, Primitive


def densify(prim: Primitive, start_yaw: float, resolution_m: float, spacing_cells: float) -> np.ndarray:
    """The primitive's relative poses, linearly refined so consecutive poses are <= spacing apart."""
    pts = np.vstack([[0.0, 0.0, start_yaw], prim.poses])
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        d = math.hypot(b[0] - a[0], b[1] - a[1]) / resolution_m
        k = max(1, int(math.ceil(d / spacing_cells - 1e-9)))
        dyaw = wrap_angle(b[2] - a[2])
        for i in range(1, k + 1):
            t = i / k
            out.append((a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * dyaw))
    out[-1] = tuple(prim.poses[-1])
    return np.asarray(out)


_DENSE: dict[tuple[int, float, float], tuple[MotionPrimitives, list[list[np.ndarray]], int]] = {}


def _dense_poses(primitives: MotionPrimitives, res: float, spacing: float) -> tuple[list[list[np.ndarray]], int]:
    """Densified primitives per heading and their reach in cells; computed once per primitive set
    (replanning builds a planner per costmap with the same primitives)."""
    key = (id(primitives), res, spacing)
    hit = _DENSE.get(key)
    if hit is None or hit[0] is not primitives:
        dense = [
            [densify(p, primitives.heading_angles[h], res, spacing) for p in primitives.for_heading(h)]
            for h in range(primitives.num_headings)
        ]
        reach = max(int(np.max(np.abs(np.floor(d[:, :2] / res + 0.5)))) for ds in dense for d in ds)
        if len(_DENSE) >= 16:
            _DENSE.clear()
        hit = _DENSE[key] = (primitives, dense, reach)
    return hit[1], hit[2]


_TABLES: dict[tuple, tuple[MotionPrimitives, list[dict]]] = {}
_ALL_BINS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _all_bins(stack: np.ndarray) -> np.ndarray:
    """``stack.all(axis=0)`` (cells lethal at every heading), once per stack: costmaps with the
    same lethal cells share one read-only stack (:meth:`Costmap.footprint_lethal_stack`)."""
    hit = _ALL_BINS.get(id(stack))
    if hit is None or hit[0] is not stack:
        if len(_ALL_BINS) >= 8:
            _ALL_BINS.clear()
        blocked = stack.all(axis=0)
        blocked.setflags(write=False)
        hit = _ALL_BINS[id(stack)] = (stack, blocked)  # the stack is kept alive: its id stays unique
    return hit[1]


def _move_tables(graph: "LatticeGraph", costmap: Costmap, nxp: int, cfg) -> list[dict]:
    """The graph's move tables, built once per primitive set, configuration and padded map
    geometry: they depend on the primitives, the resolution, the footprint bins and the
    padded grid's shape, never on the costs, and replanning builds a graph per costmap of the
    same geometry. Shared tables are read only (by :meth:`LatticeGraph.successors` and the
    compiled search)."""
    key = (id(graph.primitives), costmap.resolution_m, cfg, costmap.config.footprint_bins, nxp, graph._nyp, graph.pad)
    hit = _TABLES.get(key)
    if hit is None or hit[0] is not graph.primitives:
        if len(_TABLES) >= 16:
            _TABLES.clear()
        tables = graph._build_tables(costmap, nxp * graph._nyp, cfg)
        for t in tables:
            for v in [*t.values(), *t["fac"].values()]:
                if isinstance(v, np.ndarray):
                    v.setflags(write=False)
        hit = _TABLES[key] = (graph.primitives, tables)
    return hit[1]


class LatticeGraph:
    """Nodes, their poses and their valid moves with SMAC's traversal costs, for one costmap."""

    def __init__(self, costmap: Costmap, primitives: MotionPrimitives, cfg) -> None:
        self.costmap, self.primitives, self.config = costmap, primitives, cfg
        self.H = primitives.num_headings
        res = costmap.resolution_m
        self._dense, reach = _dense_poses(primitives, res, cfg.sample_spacing_cells)
        self._prims = [primitives.for_heading(h) for h in range(self.H)]
        self.pad = pad = reach + 1
        stack = costmap.footprint_lethal_stack(pad)
        cpad = np.pad(costmap.cost, pad, constant_values=np.inf)
        cpad = np.where(np.pad(costmap.lethal, pad, constant_values=True), np.inf, cpad)
        self._stack, self._cpad = stack, cpad
        nb, nxp, nyp = stack.shape
        self._nyp = nyp
        self._blocked = _all_bins(stack)[pad : pad + costmap.shape[0], pad : pad + costmap.shape[1]]
        self._tables = _move_tables(self, costmap, nxp, cfg)

    @functools.cached_property
    def _cf(self) -> np.ndarray:
        """The flat padded cost stack ``(bins x nxp x nyp,)``: ``inf`` where the footprint is
        lethal, the padded cell cost elsewhere (the Python reference's gather reads it)."""
        return np.where(self._stack, np.inf, self._cpad[None]).reshape(-1)

    def _build_tables(self, costmap: Costmap, plane: int, cfg) -> list[dict]:
        """Per heading: the moves' flat sample offsets and cost factors (costs not included)."""
        res, nyp = costmap.resolution_m, self._nyp
        tables = []
        a, cp = 1.0 - cfg.retrospective_penalty, cfg.cost_penalty
        for h in range(self.H):
            offs, coffs, starts = [], [], []
            for d in self._dense[h]:
                o = np.floor(d[:, :2] / res + 0.5).astype(np.int64)
                b = costmap.footprint_bin(d[:, 2])
                cell = o[:, 0] * nyp + o[:, 1]
                flat, first = np.unique(b * plane + cell, return_index=True)
                starts.append(sum(len(x) for x in offs))
                offs.append(flat)
                coffs.append(cell[first])  # each sample's cell offset in the padded (nxp, nyp) plane
            prims = self._prims[h]
            lc = np.array([p.length_m / res for p in prims])
            rot = np.array([p.kind == "rotate" for p in prims])
            turn = np.array([p.turn if p.kind in ("turn", "rotate") else 0 for p in prims])
            fac = {}
            for parent in (-1, 0, 1):
                f = np.ones(len(prims))
                f[turn != 0] = cfg.non_straight_penalty
                f[(turn != 0) & (parent != 0) & (turn != parent)] += cfg.change_penalty
                f[np.array([p.kind == "lateral" for p in prims])] = cfg.non_straight_penalty
                f[rot] = 1.0
                fac[parent] = f
            tables.append(
                dict(
                    offs=np.concatenate(offs),
                    coffs=np.concatenate(coffs),
                    starts=np.array(starts, np.int64),
                    lc=lc,
                    rot=rot,
                    fac=fac,
                    a_lc=a * lc,
                    cp_lc=cp * np.where(rot, 1.0, lc),
                    turn=turn.tolist(),  # no 0 * inf
                    dx=[p.end_cell[0] for p in prims],
                    dy=[p.end_cell[1] for p in prims],
                    hj=[p.end_heading for p in prims],
                )
            )
        return tables

    def state_pose(self, ix: int, iy: int, h: int) -> tuple[float, float, float]:
        """Pose of lattice state (ix, iy, heading index)."""
        x, y = self.costmap.cell_center(ix, iy)
        return float(x), float(y), float(self.primitives.heading_angles[h])

    def successors(self, ix: int, iy: int, h: int, parent_turn: int = 0) -> list[tuple[int, int, int, float, int, int]]:
        """Valid moves from a state: ``(ix', iy', h', cost_cells, turn, primitive index)``."""
        t = self._tables[h]
        base = (ix + self.pad) * self._nyp + (iy + self.pad)
        m = np.maximum.reduceat(self._cf[t["offs"] + base], t["starts"])
        with np.errstate(invalid="ignore"):  # 0 * inf where a penalty is 0: masked just below
            c = (
                np.where(
                    t["rot"],
                    self.config.rotation_penalty * (1.0 + self.config.cost_penalty * m),
                    t["a_lc"] + t["cp_lc"] * m,
                )
                * t["fac"][parent_turn]
            )
        c[m == np.inf] = np.inf  # a lethal footprint, whatever the penalties
        out = []
        for k, ck in enumerate(c.tolist()):
            if ck != math.inf:
                out.append((ix + t["dx"][k], iy + t["dy"][k], t["hj"][k], ck, t["turn"][k], k))
        return out
