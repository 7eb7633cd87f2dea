"""Benchmark: building a scenario's world, and stepping it (bare stepSimulation, the ceiling)."""

from __future__ import annotations

import statistics
import time


def bench(args) -> dict:
    import pybullet as p

    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world

    scenario = load_scenario(getattr(args, "scenario", None) or "paper_sim")
    repeats = 2 if args.quick else args.repeats
    builds = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        world = build_world(scenario)
        builds.append(time.perf_counter() - t0)
        world.close()
    with build_world(scenario) as world:
        cid = world.client_id
        p.setPhysicsEngineParameter(fixedTimeStep=0.001, numSolverIterations=30, physicsClientId=cid)
        n = 500 if args.quick else 3000
        t0 = time.perf_counter()
        for _ in range(n):
            p.stepSimulation(physicsClientId=cid)
        step_rate = n / (time.perf_counter() - t0)
    return {
        "scenario": scenario.name,
        "build_s_median": round(statistics.median(builds), 4),
        "empty_world_steps_per_s_1ms": round(step_rate, 1),
    }
