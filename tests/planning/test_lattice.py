"""State-lattice A*: optimality against brute force, lethal cells, detours, unknown cells, limits."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from planning.costmap import Costmap, CostmapConfig
from planning.lattice import LatticeConfig, LatticePlanner, PlanningError, densify
from planning.primitives import generate_primitives, load_nav2_primitives

EXACT = dict(goal_tolerance_m=0.0, use_analytic_expansion=False, change_penalty=0.0)


def brute_force_cost(cm: Costmap, prims, cfg: LatticeConfig, start, goal) -> float:
    """Dijkstra over the lattice graph, edges costed from world coordinates, pose by pose."""
    res, a, cp = cm.resolution_m, 1 - cfg.retrospective_penalty, cfg.cost_penalty
    dense = {
        h: [(p, densify(p, prims.heading_angles[h], res, cfg.sample_spacing_cells)) for p in prims.for_heading(h)]
        for h in range(prims.num_headings)
    }
    dist, heap = {start: 0.0}, [(0.0, start)]
    done = set()
    while heap:
        d, s = heapq.heappop(heap)
        if s in done:
            continue
        done.add(s)
        if s == goal:
            return d
        ix, iy, h = s
        x0, y0 = cm.cell_center(ix, iy)
        for p, pts in dense[h]:
            xs, ys, yaws = x0 + pts[:, 0], y0 + pts[:, 1], pts[:, 2]
            if np.any(cm.pose_lethal(xs, ys, yaws)):
                continue
            n = float(np.max(cm.cost_at(xs, ys)))
            if p.kind == "rotate":
                c = cfg.rotation_penalty * (1 + cp * n)
            else:
                c = p.length_m / res * (a + cp * n) * (cfg.non_straight_penalty if p.kind != "straight" else 1.0)
            t = (ix + p.end_cell[0], iy + p.end_cell[1], p.end_heading)
            if d + c < dist.get(t, math.inf):
                dist[t] = d + c
                heapq.heappush(heap, (d + c, t))
    return math.inf


def random_map(seed: int, n: int = 14, footprint: bool = False) -> Costmap:
    rng = np.random.default_rng(seed)
    tau = rng.uniform(0.2, 1.0, (n, n))
    tau[rng.uniform(size=(n, n)) < 0.12] = np.nan
    lethal = rng.uniform(size=(n, n)) < 0.10
    cfg = CostmapConfig(use_footprint=footprint, footprint_length_m=1.4, footprint_width_m=0.6)
    return Costmap.from_tau(tau, (0.0, 0.0), 1.0, cfg, lethal=lethal)


def free_state(cm: Costmap, planner: LatticePlanner, rng) -> tuple[int, int, int]:
    while True:
        ix, iy, h = int(rng.integers(cm.shape[0])), int(rng.integers(cm.shape[1])), int(rng.integers(16))
        if not cm.pose_lethal(*planner.state_pose(ix, iy, h)):
            return ix, iy, h


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("model,distance,footprint", [("ackermann", "dubins", False), ("diff", "se2", True)])
def test_cost_equals_brute_force_dijkstra(seed, model, distance, footprint):
    cm = random_map(seed, footprint=footprint)
    prims = generate_primitives(1.0, 2.0, model, 16)
    cfg = LatticeConfig(**EXACT, use_obstacle_heuristic=False, distance_heuristic=distance)
    planner = LatticePlanner(cm, prims, cfg)
    rng = np.random.default_rng(100 + seed)
    checked = 0
    for _ in range(4):
        s, g = free_state(cm, planner, rng), free_state(cm, planner, rng)
        truth = brute_force_cost(cm, prims, cfg, s, g)
        r = planner.plan(planner.state_pose(*s), planner.state_pose(*g))
        if math.isinf(truth):
            assert r.status == "not_found"
            continue
        checked += 1
        assert r.found, r.reason
        assert r.cost / cm.resolution_m == pytest.approx(truth, rel=1e-9, abs=1e-9)
    assert checked >= 1


def test_default_heuristic_is_near_optimal():
    cm = random_map(5, n=16)
    prims = generate_primitives(1.0, 2.0, "diff", 16)
    cfg = LatticeConfig(**EXACT)
    planner = LatticePlanner(cm, prims, cfg)
    rng = np.random.default_rng(7)
    for _ in range(3):
        s, g = free_state(cm, planner, rng), free_state(cm, planner, rng)
        truth = brute_force_cost(cm, prims, cfg, s, g)
        r = planner.plan(planner.state_pose(*s), planner.state_pose(*g))
        if math.isfinite(truth):
            assert truth - 1e-9 <= r.cost / cm.resolution_m <= 1.10 * truth


def corridor_map(gap: bool, unknown: bool = False) -> Costmap:
    """10 x 6 m at 0.1 m; a band at x in [4, 5] m: lethal, with a gap at y in [4.5, 5.5] if ``gap``."""
    tau = np.ones((100, 60))
    if unknown:
        tau[40:50, :] = np.nan
    else:
        tau[40:50, :] = 0.0
        if gap:
            tau[40:50, 45:55] = 1.0
    return Costmap.from_tau(tau, (0.0, 0.0), 0.1)


@pytest.fixture(scope="module")
def prims01():
    return generate_primitives(0.1, 0.5, "diff", 16)


def test_path_never_enters_lethal_and_takes_the_gap(prims01):
    cm = corridor_map(gap=True)
    r = LatticePlanner(cm, prims01).plan((1.0, 1.0, 0.0), (9.0, 1.0, 0.0))
    assert r.found, r.reason
    assert not np.any(cm.pose_lethal(r.poses[:, 0], r.poses[:, 1], r.poses[:, 2]))
    crossing = r.poses[(r.poses[:, 0] > 4.0) & (r.poses[:, 0] < 5.0)]
    assert len(crossing) and np.all((crossing[:, 1] > 4.5) & (crossing[:, 1] < 5.5))
    assert np.hypot(*(r.poses[-1, :2] - [9.0, 1.0])) <= 0.26
    blocked = corridor_map(gap=False)
    r2 = LatticePlanner(blocked, prims01).plan((1.0, 1.0, 0.0), (9.0, 1.0, 0.0))
    assert r2.status == "not_found" and "no path" in r2.reason


def test_cheap_detour_beats_expensive_straight_line(prims01):
    tau = np.ones((120, 60))
    tau[50:70, 10:50] = 0.1  # costly, not lethal, straight across the direct line
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    r = LatticePlanner(cm, prims01).plan((2.0, 3.0, 0.0), (10.0, 3.0, 0.0))
    assert r.found
    n = cm.cost_at(r.poses[:, 0], r.poses[:, 1])
    assert np.all(n < 0.5), "the path crossed the costly patch instead of going round"
    # without the detour (patch spans the map) it crosses at the patch's cost
    tau[50:70, :] = 0.1
    r2 = LatticePlanner(Costmap.from_tau(tau, (0.0, 0.0), 0.1), prims01).plan((2.0, 3.0, 0.0), (10.0, 3.0, 0.0))
    assert r2.found and r2.length_m < 9.0


def test_unknown_cells_are_crossed_at_their_cost(prims01):
    cm_unknown = corridor_map(gap=False, unknown=True)
    r = LatticePlanner(cm_unknown, prims01).plan((1.0, 3.0, 0.0), (9.0, 3.0, 0.0))
    assert r.found and r.length_m < 8.5
    tau = np.ones((100, 60))
    tau[40:50, :] = 0.5  # known, with the same cost as unknown (0.5)
    same = LatticePlanner(Costmap.from_tau(tau, (0, 0), 0.1), prims01).plan((1.0, 3.0, 0.0), (9.0, 3.0, 0.0))
    assert r.cost == pytest.approx(same.cost, rel=1e-9)


def test_unknown_cost_is_configurable(prims01):
    tau = np.ones((100, 60))
    tau[40:50, :] = np.nan
    cheap = LatticePlanner(Costmap.from_tau(tau, (0, 0), 0.1, CostmapConfig(unknown_cost=0.1)), prims01)
    dear = LatticePlanner(Costmap.from_tau(tau, (0, 0), 0.1, CostmapConfig(unknown_cost=0.9)), prims01)
    a = cheap.plan((1.0, 3.0, 0.0), (9.0, 3.0, 0.0))
    b = dear.plan((1.0, 3.0, 0.0), (9.0, 3.0, 0.0))
    assert a.found and b.found and b.cost > a.cost + 1.0


@pytest.mark.parametrize("model,res", [("ackermann", 0.1), ("diff", 0.05), ("omni", 0.05)])
def test_nav2_primitives_plan_on_matching_map(nav2_file, model, res):
    prims = load_nav2_primitives(nav2_file(model))
    n = int(round(6.0 / res))
    tau = np.ones((n, n))
    tau[int(2.5 / res) : int(3.5 / res), : int(4.0 / res)] = 0.0  # a wall to go round
    cm = Costmap.from_tau(tau, (0.0, 0.0), res)
    r = LatticePlanner(cm, prims, LatticeConfig(max_planning_time_s=20)).plan((1.0, 1.0, 0.0), (5.0, 1.0, 0.0))
    assert r.found, r.reason
    assert not np.any(cm.pose_lethal(r.poses[:, 0], r.poses[:, 1], r.poses[:, 2]))
    assert np.hypot(*(r.poses[-1, :2] - [5.0, 1.0])) <= 0.26
    with pytest.raises(ValueError, match="resolution"):
        LatticePlanner(Costmap.from_tau(np.ones((10, 10)), (0, 0), 2 * res), prims)


def test_bad_requests_are_clear_errors(prims01):
    cm = corridor_map(gap=True)
    planner = LatticePlanner(cm, prims01)
    with pytest.raises(PlanningError, match="start .* is off the map"):
        planner.plan((-1.0, 1.0, 0.0), (9.0, 1.0, 0.0))
    with pytest.raises(PlanningError, match="goal .* in collision"):
        planner.plan((1.0, 1.0, 0.0), (4.5, 1.0, 0.0))
    with pytest.raises(PlanningError, match="three finite numbers"):
        planner.plan((1.0, 1.0), (9.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="unknown key"):
        LatticeConfig.from_dict({"cost_penalti": 3})
    for key in ("analytic_expansion_ratio", "analytic_expansion_max_cost", "non_straight_penalty"):
        with pytest.raises(ValueError, match=key):  # a NaN max_cost switched the curves' cost cap off
            LatticeConfig(**{key: float("nan")})
    with pytest.raises(ValueError, match="analytic_expansion_ratio"):
        LatticeConfig(analytic_expansion_ratio=0.0)  # the countdown divides by it


def test_limits_report_their_reason(prims01):
    cm = corridor_map(gap=True)
    r = LatticePlanner(cm, prims01, LatticeConfig(max_iterations=5)).plan((1.0, 1.0, 0.0), (9.0, 1.0, 0.0))
    assert r.status == "not_found" and "iteration limit 5" in r.reason and r.expansions == 5
    r = LatticePlanner(cm, prims01, LatticeConfig(max_planning_time_s=1e-6, use_analytic_expansion=False)).plan(
        (1.0, 1.0, 0.0), (9.0, 1.0, 0.0)
    )
    assert r.status == "timed_out" and "time limit" in r.reason


def test_traversal_cost_penalties(prims01):
    cm = Costmap.from_tau(np.full((40, 40), 0.75), (0.0, 0.0), 0.1)  # n = 0.25 everywhere
    cfg = LatticeConfig()
    planner = LatticePlanner(cm, prims01, cfg)
    base = (1 - cfg.retrospective_penalty) + cfg.cost_penalty * 0.25
    by_kind = {}
    for parent in (-1, 0, 1):
        for jx, jy, jh, c, turn, k in planner.successors(20, 20, 0, parent):
            p = prims01.for_heading(0)[k]
            raw = p.length_m / 0.1 * base
            if p.kind == "straight":
                assert c == pytest.approx(raw)
            elif p.kind == "rotate":
                assert c == pytest.approx(cfg.rotation_penalty * (1 + cfg.cost_penalty * 0.25))
            elif parent != 0 and turn != parent:
                assert c == pytest.approx(raw * (cfg.non_straight_penalty + cfg.change_penalty))
            else:
                assert c == pytest.approx(raw * cfg.non_straight_penalty)
            by_kind[p.kind] = True
    assert set(by_kind) == {"straight", "turn", "rotate"}


def test_analytic_expansion_ends_on_the_exact_goal(prims01):
    cm = Costmap.from_tau(np.ones((60, 60)), (0.0, 0.0), 0.1)
    r = LatticePlanner(cm, prims01).plan((1.0, 3.0, 0.0), (4.03, 3.27, 0.3))
    assert r.found and "analytic" in r.reason
    assert np.allclose(r.poses[-1], [4.03, 3.27, 0.3], atol=1e-6)
    assert np.allclose(r.poses[0], [1.0, 3.0, 0.0])
