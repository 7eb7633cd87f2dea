"""Planning benchmark: lattice plan time on the paper_sim oracle costmap, and BIT*/RRT* cost ratios.

The problem: ``paper_sim``'s ground-truth costmap at 0.1 m (tau 1 favourable, 0.2 not),
its start and goal (15 m apart, the straight line crossing ice), 16 headings. Every path
is charged with the same measure, ``∫ (1 - retro + cost_penalty n) ds``
(:func:`planning.evaluate.path_cost_integral`), so ``cost_ratio_<planner>`` compares like
with like; the lattice's own search cost (with turn penalties) is reported beside it.
"""

from __future__ import annotations

import argparse
import statistics
import time


def bench(args: argparse.Namespace) -> dict:
    from envs.world.scenario import load_scenario
    from planning.evaluate import bad_fraction, path_cost_integral
    from planning.lattice import LatticePlanner
    from planning.primitives import generate_primitives
    from planning.sampling import SamplingConfig, SamplingPlanner
    from scripts.plan import oracle_costmap

    repeats = max(1, int(getattr(args, "repeats", 5)))
    quick = bool(getattr(args, "quick", False))
    scenario = load_scenario("paper_sim")
    costmap, gt = oracle_costmap(scenario, 0.1)
    start, goal = scenario.start, scenario.goal
    out: dict = {"problem": {"scenario": "paper_sim", "resolution_m": 0.1, "headings": 16,
                             "goal_distance_m": round(scenario.goal_distance_m(), 3),
                             "map_cells": list(costmap.shape)}}

    prims = generate_primitives(0.1, 0.5, "diff", 16)
    t0 = time.perf_counter()
    planner = LatticePlanner(costmap, prims)
    prepare_ms = (time.perf_counter() - t0) * 1e3
    planner.plan(start, goal)  # warm-up (imports, caches)
    times, result = [], None
    for _ in range(repeats if not quick else min(repeats, 3)):
        result = planner.plan(start, goal)
        times.append(result.plan_ms)
    assert result is not None
    lattice_eval = path_cost_integral(costmap, result.poses)
    out["lattice"] = {
        "primitives": prims.source, "status": result.status, "reason": result.reason,
        "plan_ms_median": round(statistics.median(times), 2), "plan_ms_all": [round(t, 2) for t in times],
        "prepare_ms": round(prepare_ms, 2), "expansions": result.expansions,
        "search_cost_m": round(result.cost, 4), "path_cost_m": round(lattice_eval, 4),
        "length_m": round(result.length_m, 3), "bad_fraction": round(bad_fraction(result.poses, gt.favorable_at), 4),
        "target_ms": 100, "goal_ms": 50,
    }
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
            entry.update({"path_cost_m_median": round(med, 4), "length_m_median": round(statistics.median(lengths), 3),
                          "path_costs_m": [round(c, 4) for c in costs]})
            out[f"cost_ratio_{name}"] = round(med / lattice_eval, 4)
        else:
            out[f"cost_ratio_{name}"] = None
        out[name] = entry
    out["lattice_plan_ms_median"] = out["lattice"]["plan_ms_median"]
    return out
