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

    from envs.session import Go2Session, SessionConfig
    from envs.world.scenario import load_scenario
    from envs.world.sim import SimConfig
    from envs.world.terrain import build_flat_world

    cfg = SimConfig()
    config = SessionConfig(sim=cfg, camera=None, foot_sensor=None)
    if world_name == "flat":
        session = Go2Session(None, config, world=build_flat_world(1.1))
    else:
        session = Go2Session(load_scenario(world_name), config)
    cid = session.client_id
    ce = config.controller.control_every
    walk_rtf, bare_rtf, walk_cpu, bare_cpu = [], [], [], []
    falls = 0
    for _ in range(repeats):
        session.reset()
        for _ in range(250 // ce):
            session.tick()
        session.set_command(0.5, 0.0, 0.0)
        for _ in range(250 // ce):
            session.tick()
        state = p.saveState(physicsClientId=cid)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps // ce):
            session.tick()
        walk_rtf.append(steps * cfg.time_step_s / (time.perf_counter() - t0))
        walk_cpu.append(steps * cfg.time_step_s / (time.process_time() - c0))
        falls += session.falls  # reset() restarts the count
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
        "falls": falls,
        "walk_rtf_median": float(np.median(walk_rtf)),
        "walk_rtf_max": float(np.max(walk_rtf)),
        "bare_step_rtf_median": float(np.median(bare_rtf)),
        "bare_step_rtf_max": float(np.max(bare_rtf)),
        # per CPU second of this process: the figures to compare on a shared machine
        "walk_rtf_cpu_median": float(np.median(walk_cpu)),
        "bare_step_rtf_cpu_median": float(np.median(bare_cpu)),
        "walk_vs_bare_cpu": float(np.median(walk_cpu) / np.median(bare_cpu)),
    }
    session.close()
    return out


def bench(args: argparse.Namespace) -> dict:
    """Walking and bare-stepping real-time factors per world (a dict for ``go2trav bench``)."""
    quick = bool(getattr(args, "quick", False))
    repeats = max(1, int(getattr(args, "repeats", 3)) if not quick else 1)
    steps = 1000 if quick else 5000
    worlds = ["flat"] if quick else ["flat", "paper_sim"]
    return {w: _measure(w, steps, repeats) for w in worlds}
