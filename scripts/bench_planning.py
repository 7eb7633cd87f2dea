"""Planning benchmark: lattice plan time on the paper_sim oracle costmap, and BIT*/RRT* cost ratios.

The problem: ``paper_sim``'s ground-truth costmap at 0.1 m (tau 1 favourable, 0.2 not),
its start and goal (15 m apart, the straight line crossing ice), 16 headings. Every path
is charged with the same measure, ``∫ (1 - retro + cost_penalty n) ds``
(:func:`planning.evaluate.path_cost_integral`), so ``cost_ratio_<planner>`` compares like
with like; the lattice's own search cost (with turn penalties) is reported beside it.

``plan_ms_cold`` is the first plan of a freshly built planner (what ``go2trav plan``
reports as ``plan_ms``); ``plan_ms_median`` the warm replans of the same planner. The
compiled search core is loaded (or compiled, the first time on a machine) once per process,
at the first planner's construction: ``core_load_ms``, outside every ``plan_ms``. The
maze-like case (:func:`maze_costmap`) has walls of lethal unfavourable ground that force a
winding path.
"""

from __future__ import annotations

import argparse
import statistics
import time


def maze_costmap():
    """A 20 x 10 m maze-like costmap at 0.1 m and its start and goal (deterministic, seed 0).

    Two 0.6 m walls of lethal unfavourable ground (tau 0, below ``lethal_tau``) at x = 7 m
    (y 0-6.5 m, open at the top) and x = 13 m (y 3.5-10 m, open at the bottom), and seeded
    unfavourable patches (tau 0.2) elsewhere; start (1, 5, 0), goal (19, 5, 0).
    """
    import numpy as np

    from planning.costmap import Costmap

    res, nx, ny = 0.1, 200, 100
    rng = np.random.default_rng(0)
    tau = np.ones((nx, ny))
    for _ in range(25):
        cx, cy, r = rng.integers(0, nx), rng.integers(0, ny), rng.integers(5, 15)
        tau[max(0, cx - r) : cx + r, max(0, cy - r) : cy + r] = 0.2
    tau[67:73, 0:65] = 0.0
    tau[127:133, 35:100] = 0.0
    tau[0:20, 40:60] = 1.0  # keep start and goal on favourable ground
    tau[180:200, 40:60] = 1.0
    return Costmap.from_tau(tau, (0.0, 0.0), res), (1.0, 5.0, 0.0), (19.0, 5.0, 0.0)


def _lattice_case(costmap, prims, start, goal, repeats: int) -> tuple[dict, object]:
    """Cold plan (fresh planner), warm replans of the same planner, construction time."""
    from planning.lattice import LatticePlanner

    t0 = time.perf_counter()
    planner = LatticePlanner(costmap, prims)
    prepare_ms = (time.perf_counter() - t0) * 1e3
    c0 = time.process_time()
    cold = planner.plan(start, goal)
    cold_cpu = (time.process_time() - c0) * 1e3
    times, cpu, result = [], [], cold
    for _ in range(repeats):
        c0 = time.process_time()
        result = planner.plan(start, goal)
        cpu.append((time.process_time() - c0) * 1e3)
        times.append(result.plan_ms)
    return {
        "status": result.status,
        "reason": result.reason,
        "plan_ms_cold": round(cold.plan_ms, 2),
        "plan_ms_median": round(statistics.median(times), 2),
        "plan_ms_all": [round(t, 2) for t in times],
        # CPU ms of this process (steadier than wall ms on a shared machine)
        "plan_cpu_ms_cold": round(cold_cpu, 2),
        "plan_cpu_ms_median": round(statistics.median(cpu), 2),
        "prepare_ms": round(prepare_ms, 2),
        "expansions": result.expansions,
        "search_cost_m": round(result.cost, 4),
        "length_m": round(result.length_m, 3),
    }, result


def bench(args: argparse.Namespace) -> dict:
    from envs.world.scenario import load_scenario
    from planning.evaluate import bad_fraction, path_cost_integral
    from planning.primitives import generate_primitives
    from planning.sampling import SamplingConfig, SamplingPlanner
    from scripts.plan import oracle_costmap

    repeats = max(1, int(getattr(args, "repeats", 5)))
    quick = bool(getattr(args, "quick", False))
    scenario = load_scenario("paper_sim")
    costmap, gt = oracle_costmap(scenario, 0.1)
    start, goal = scenario.start, scenario.goal
    out: dict = {
        "problem": {
            "scenario": "paper_sim",
            "resolution_m": 0.1,
            "headings": 16,
            "goal_distance_m": round(scenario.goal_distance_m(), 3),
            "map_cells": list(costmap.shape),
        }
    }

    prims = generate_primitives(0.1, 0.5, "diff", 16)
    from planning import compiled_search

    t0 = time.perf_counter()
    compiled_search.warm_up()
    out["core_load_ms"] = round((time.perf_counter() - t0) * 1e3, 1)
    n = repeats if not quick else min(repeats, 3)
    lattice, result = _lattice_case(costmap, prims, start, goal, n)
    lattice_eval = path_cost_integral(costmap, result.poses)
    out["lattice"] = {
        "primitives": prims.source,
        **lattice,
        "path_cost_m": round(lattice_eval, 4),
        "bad_fraction": round(bad_fraction(result.poses, gt.favorable_at), 4),
        "target_cold_ms": 30,
        "target_warm_ms": 15,
    }
    maze_map, maze_start, maze_goal = maze_costmap()
    out["maze"] = {**_lattice_case(maze_map, prims, maze_start, maze_goal, n)[0], "target_ms": 50}
    runs = 1 if quick else min(repeats, 3)
    for name in ("bitstar", "rrtstar"):
        costs, lengths, statuses = [], [], []
        for k in range(runs):
            sp = SamplingPlanner(costmap, SamplingConfig(planner=name, time_limit_s=1.0, seed=k))
            r = sp.plan(start, goal)
            statuses.append(r.status)
            if r.found:
                costs.append(path_cost_integral(costmap, r.poses))
                lengths.append(r.length_m)
        entry: dict = {"time_limit_s": 1.0, "runs": runs, "statuses": statuses}
        if costs:
            med = statistics.median(costs)
            entry.update(
                {
                    "path_cost_m_median": round(med, 4),
                    "length_m_median": round(statistics.median(lengths), 3),
                    "path_costs_m": [round(c, 4) for c in costs],
                }
            )
            out[f"cost_ratio_{name}"] = round(med / lattice_eval, 4)
        else:
            out[f"cost_ratio_{name}"] = None
        out[name] = entry
    out["lattice_plan_ms_median"] = out["lattice"]["plan_ms_median"]
    out["lattice_plan_ms_cold"] = out["lattice"]["plan_ms_cold"]
    out["maze_plan_ms_cold"] = out["maze"]["plan_ms_cold"]
    return out
