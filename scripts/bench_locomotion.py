"""Benchmark: walking (trot controller, no camera) beside bare stepSimulation in the same world.

For each world (a flat plane, and ``paper_sim`` unless ``--quick``) the Go2 trots at
0.5 m/s; then, from the same saved state, the same number of bare ``stepSimulation``
calls run with the robot in the world (the ceiling). Real-time factors are sim s / wall s
on one core, and sim s / CPU s of this process (``*_cpu_*``, steadier on a shared machine).
"""

from __future__ import annotations

import argparse
import time


def _measure(world_name: str, steps: int, repeats: int) -> dict:
    import numpy as np
    import pybullet as p

    from envs.go2.locomotion import TrotController, Walker
    from envs.go2.robot import Go2Robot
    from envs.world.sim import SimConfig, add_flat_ground, configure, connect

    cfg = SimConfig()
    cid = connect(cfg)
    start = (0.0, 0.0, 0.0)
    height = None
    world = None
    if world_name == "flat":
        add_flat_ground(cid, 1.1)
    else:
        from envs.world.scenario import load_scenario
        from envs.world.terrain import build_world

        world = build_world(load_scenario(world_name), cid)
        configure(cid, cfg)
        gt = world.ground_truth
        height = lambda x, y: float(gt.height_at(x, y))  # noqa: E731
        start = world.scenario.start
    robot = Go2Robot(cid, time_step_s=cfg.time_step_s, ground_height=height)
    walker = Walker(robot, TrotController(robot))
    walk_rtf, bare_rtf, walk_cpu, bare_cpu = [], [], [], []
    for _ in range(repeats):
        walker.reset(*start)
        walker.step(250)
        walker.set_command(0.5, 0.0, 0.0)
        walker.step(250)
        state = p.saveState(physicsClientId=cid)
        t0, c0 = time.perf_counter(), time.process_time()
        walker.step(steps)
        walk_rtf.append(steps * cfg.time_step_s / (time.perf_counter() - t0))
        walk_cpu.append(steps * cfg.time_step_s / (time.process_time() - c0))
        p.restoreState(state, physicsClientId=cid)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=cid)
        bare_rtf.append(steps * cfg.time_step_s / (time.perf_counter() - t0))
        bare_cpu.append(steps * cfg.time_step_s / (time.process_time() - c0))
        p.removeState(state, physicsClientId=cid)
    out = {
        "physics_dt_s": cfg.time_step_s,
        "steps": steps,
        "falls": walker.falls,
        "walk_rtf_median": float(np.median(walk_rtf)),
        "walk_rtf_max": float(np.max(walk_rtf)),
        "bare_step_rtf_median": float(np.median(bare_rtf)),
        "bare_step_rtf_max": float(np.max(bare_rtf)),
        # per CPU second of this process: the figures to compare on a shared machine
        "walk_rtf_cpu_median": float(np.median(walk_cpu)),
        "bare_step_rtf_cpu_median": float(np.median(bare_cpu)),
        "walk_vs_bare_cpu": float(np.median(walk_cpu) / np.median(bare_cpu)),
    }
    if world is not None:
        world.close()
    p.disconnect(cid)
    return out


def bench(args: argparse.Namespace) -> dict:
    """Walking and bare-stepping real-time factors per world (a dict for ``go2trav bench``)."""
    quick = bool(getattr(args, "quick", False))
    repeats = max(1, int(getattr(args, "repeats", 3)) if not quick else 1)
    steps = 1000 if quick else 5000
    worlds = ["flat"] if quick else ["flat", "paper_sim"]
    return {w: _measure(w, steps, repeats) for w in worlds}
