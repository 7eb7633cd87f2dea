"""The compiled lattice search equals the pure-Python reference: same costs, expansions and paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.costmap import Costmap, CostmapConfig
from planning.heuristics import DistanceHeuristic, obstacle_heuristic
from planning.lattice import LatticeConfig, LatticePlanner
from planning.lattice_core import dubins_distance
from planning.primitives import generate_primitives


def random_map(seed: int, shape=(70, 50)) -> Costmap:
    """0.1 m cells: smooth random cost, unknown cells, and lethal blobs (seeded)."""
    rng = np.random.default_rng(seed)
    coarse = rng.uniform(0.1, 1.0, (shape[0] // 5 + 1, shape[1] // 5 + 1))
    tau = np.kron(coarse, np.ones((5, 5)))[: shape[0], : shape[1]]
    tau[rng.uniform(size=shape) < 0.03] = np.nan
    lethal = np.kron(rng.uniform(size=coarse.shape) < 0.12, np.ones((5, 5), bool))[: shape[0], : shape[1]]
    return Costmap.from_tau(
        tau, (-1.0, 2.0), 0.1, CostmapConfig(footprint_length_m=0.5, footprint_width_m=0.3), lethal=lethal
    )


def free_pose(cm: Costmap, rng) -> tuple[float, float, float]:
    x0, x1, y0, y1 = cm.extent
    while True:
        p = (rng.uniform(x0, x1), rng.uniform(y0, y1), rng.uniform(-math.pi, math.pi))
        if not cm.pose_lethal(*p):
            return p


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("model,distance", [("diff", "auto"), ("omni", "auto"), ("diff", "none")])
def test_compiled_search_equals_python_reference(seed, model, distance):
    cm = random_map(seed)
    prims = generate_primitives(0.1, 0.5, model, 16)
    kw = {"distance_heuristic": distance, "change_penalty": 0.05 * (seed % 2)}
    ref = LatticePlanner(cm, prims, LatticeConfig(compiled_search=False, **kw))
    fast = LatticePlanner(cm, prims, LatticeConfig(**kw))
    assert fast._core is not None and ref._core is None
    rng = np.random.default_rng(1000 + seed)
    found = 0
    for _ in range(3):
        s, g = free_pose(cm, rng), free_pose(cm, rng)
        a, b = ref.plan(s, g), fast.plan(s, g)
        assert (a.status, a.reason, a.expansions) == (b.status, b.reason, b.expansions)
        assert a.cost == b.cost or (math.isinf(a.cost) and math.isinf(b.cost))
        np.testing.assert_array_equal(a.poses, b.poses)
        found += a.found
    assert found >= 1


def test_dubins_transcription_matches_ompl():
    ompl = DistanceHeuristic("dubins", 0.5)
    rng = np.random.default_rng(7)
    for _ in range(2000):
        a = rng.uniform(-3, 3, 3)
        b = rng.uniform(-3, 3, 3)
        if rng.uniform() < 0.2:  # lattice-like: same heading, on a grid
            b[2] = a[2]
            b[:2] = np.round(b[:2], 1)
        assert dubins_distance(*a, *b, 0.5) == pytest.approx(ompl.distance(a, b), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("downsample", [False, True])
def test_compiled_obstacle_heuristic_equals_scipy(downsample):
    cm = random_map(5)
    blocked = cm.footprint_lethal_stack(0).all(axis=0)
    for goal in ((3, 4), (60, 40), (35, 20)):
        ref = obstacle_heuristic(cm.cost, blocked, goal, 2.0, 0.015, downsample)
        fast = obstacle_heuristic(cm.cost, blocked, goal, 2.0, 0.015, downsample, compiled=True)
        np.testing.assert_array_equal(ref, fast)


@pytest.mark.parametrize("downsample", [False, True])
def test_lazy_obstacle_heuristic_settles_only_what_it_is_asked_and_equals_scipy(downsample):
    """The compiled search's lazy Dijkstra: any order of queries gives scipy's distances, and a
    query near the goal settles a small part of the grid (the point of settling lazily)."""
    from planning.compiled_search import LazyObstacleHeuristic
    from planning.heuristics import coarse_cost

    cm = random_map(5)
    blocked = cm.footprint_lethal_stack(0).all(axis=0)
    rng = np.random.default_rng(2)
    nx, ny = cm.shape
    for goal in ((3, 4), (60, 40), (35, 20)):
        ref = obstacle_heuristic(cm.cost, blocked, goal, 2.0, 0.015, downsample)
        coarse, f = coarse_cost(cm.cost, blocked, downsample)
        lazy = LazyObstacleHeuristic(coarse, (goal[0] // f, goal[1] // f), 1.0 - 0.015, 2.0, f)
        near = (min(goal[0] + 2, nx - 1), goal[1])
        assert lazy.at(*near) == ref[near]
        done = lazy.arrays[2]
        assert 0 < done.sum() < 0.2 * done.size
        for ix, iy in zip(rng.integers(0, nx, 300), rng.integers(0, ny, 300)):
            assert lazy.at(ix, iy) == ref[ix, iy]  # inf where unreachable or blocked
        full = np.repeat(np.repeat(lazy.settle_all(), f, axis=0), f, axis=1)[:nx, :ny]
        np.testing.assert_array_equal(full, ref)
    off = LazyObstacleHeuristic.off()
    assert off.at(5, 7) == 0.0 and off.at(0, 0) == 0.0


@pytest.mark.parametrize("compiled", [True, False])
def test_move_tables_shared_across_costmaps_of_one_geometry_plan_the_same(compiled):
    """Replanning builds a planner per costmap: the move tables (and the compiled search's
    flat copy) are built once per geometry and give the plans a fresh build gives."""
    from planning import compiled_search, node_lattice

    prims = generate_primitives(0.1, 0.5, "diff", 16)
    cfg = LatticeConfig(compiled_search=compiled)
    rng = np.random.default_rng(5)
    starts_goals = []
    a, b = random_map(10), random_map(11)  # same shape, resolution and footprint; other costs
    for cm in (a, b):
        starts_goals.append([(free_pose(cm, rng), free_pose(cm, rng)) for _ in range(2)])
    first = LatticePlanner(a, prims, cfg)
    shared = LatticePlanner(b, prims, cfg)
    assert shared.graph._tables is first.graph._tables
    if compiled:
        assert shared._core.offs is first._core.offs
    cached = [shared.plan(s, g) for s, g in starts_goals[1]]
    node_lattice._TABLES.clear()
    compiled_search._FLAT.clear()
    fresh = LatticePlanner(b, prims, cfg)
    assert fresh.graph._tables is not first.graph._tables
    for p, q in zip(cached, (fresh.plan(s, g) for s, g in starts_goals[1])):
        assert (p.status, p.reason, p.expansions, p.cost) == (q.status, q.reason, q.expansions, q.cost)
        np.testing.assert_array_equal(p.poses, q.poses)
    assert LatticePlanner(random_map(12, shape=(60, 50)), prims, cfg).graph._tables is not fresh.graph._tables


@pytest.mark.parametrize("cost_penalty,rotation_penalty", [(0.0, 5.0), (2.0, 0.0), (0.0, 0.0)])
def test_zero_penalties_never_plan_through_lethal_cells(cost_penalty, rotation_penalty):
    """A lethal footprint is no move whatever the penalties (0 * inf was NaN, and NaN is not inf):
    around a lethal block both searches find the same collision-free path; through a wall, none."""
    tau = np.ones((60, 40))
    tau[25:35, 0:30] = 0.0
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    prims = generate_primitives(0.1, 0.5, "diff", 16)
    cfg = dict(cost_penalty=cost_penalty, rotation_penalty=rotation_penalty)
    results = [
        LatticePlanner(cm, prims, LatticeConfig(compiled_search=c, **cfg)).plan((1.0, 1.5, 0.0), (5.0, 1.5, 0.0))
        for c in (False, True)
    ]
    assert all(r.found for r in results) and results[0].cost == results[1].cost
    assert not any(cm.pose_lethal(r.poses[:, 0], r.poses[:, 1], r.poses[:, 2]).any() for r in results)
    planner = LatticePlanner(cm, prims, LatticeConfig(**cfg))
    assert all(math.isfinite(m[3]) for m in planner.successors(27, 20, 0))  # inside the block: rotations at most
    wall = np.ones((60, 40))
    wall[28:32, :] = 0.0
    cw = Costmap.from_tau(wall, (0.0, 0.0), 0.1, CostmapConfig(use_footprint=False))
    for c in (False, True):
        off = dict(use_analytic_expansion=False, use_obstacle_heuristic=False, compiled_search=c)
        r = LatticePlanner(cw, prims, LatticeConfig(**cfg, **off)).plan((1.0, 2.0, 0.0), (5.0, 2.0, 0.0))
        assert r.status == "not_found"
