"""Benchmark: walking (trot controller, no camera) beside bare stepSimulation in the same world.

For each world (a flat plane, and ``paper_sim`` unless ``--quick``) the Go2 trots at
0.5 m/s; then, from the same saved state, the same number of bare ``stepSimulation``
calls run with the robot in the world. Real-time factors are sim s / wall s on one core,
and sim s / CPU s of this process (``*_cpu_*``, steadier on a shared machine).

Two ceilings, both measured in the same run:

* ``bare_step_*``: bare stepping from the walk's state. Nothing drives the joints, so the
  robot folds onto its belly in the first few hundred steps and the rest steps a robot lying with
  its body and legs on the ground (``contacts_end_bare`` robot contact points at the end,
  against ``contacts_end_walk`` after the walk): each step costs about twice a walking step's
  physics. Walking / bare stepping (``walk_rtf_median / bare_step_rtf_median``) is the ratio
  issue 22's table asks for; it flatters the controller.
* ``walk_physics_*``: the walk's own physics, the wall time spent inside ``stepSimulation``
  during the timed walk (:attr:`envs.go2.robot.Go2Robot.physics_s`). ``walk_vs_own_physics``
  (median over repeats of walk time's physics share) is walking's rate as a fraction of the
  rate of its own physics alone: the ceiling a faster controller could approach.

Both controllers walk in the same run: the reference (the top-level keys of each world) and
the compiled one (``controller.backend: compiled``, :mod:`envs.go2.compiled_controller`; the
same keys under ``compiled``), each with its own bare-stepping phase.
"""

from __future__ import annotations

import argparse
import time


def _measure(world_name: str, steps: int, repeats: int, backend: str = "reference") -> dict:
    import numpy as np
    import pybullet as p

    from envs.go2.locomotion import ControllerConfig
    from envs.session import Go2Session, SessionConfig
    from envs.world.scenario import load_scenario
    from envs.world.sim import SimConfig
    from envs.world.terrain import build_flat_world

    cfg = SimConfig()
    config = SessionConfig(sim=cfg, controller=ControllerConfig(backend=backend), camera=None, foot_sensor=None)
    if world_name == "flat":
        session = Go2Session(None, config, world=build_flat_world(1.1))
    else:
        session = Go2Session(load_scenario(world_name), config)
    cid = session.client_id
    ce = config.controller.control_every
    walk_rtf, bare_rtf, walk_cpu, bare_cpu = [], [], [], []
    physics_rtf, own_share, contacts_walk, contacts_bare = [], [], [], []
    robot = session.robot
    falls = 0
    for _ in range(repeats):
        session.reset()
        for _ in range(250 // ce):
            session.tick()
        session.set_command(0.5, 0.0, 0.0)
        for _ in range(250 // ce):
            session.tick()
        state = p.saveState(physicsClientId=cid)
        t0, c0, phys0 = time.perf_counter(), time.process_time(), robot.physics_s
        for _ in range(steps // ce):
            session.tick()
        wall = time.perf_counter() - t0
        walk_rtf.append(steps * cfg.time_step_s / wall)
        walk_cpu.append(steps * cfg.time_step_s / (time.process_time() - c0))
        physics = robot.physics_s - phys0
        physics_rtf.append(steps * cfg.time_step_s / physics)
        own_share.append(physics / wall)
        contacts_walk.append(len(p.getContactPoints(bodyA=robot.body_id, physicsClientId=cid)))
        falls += session.falls  # reset() restarts the count
        p.restoreState(state, physicsClientId=cid)
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            p.stepSimulation(physicsClientId=cid)
        bare_rtf.append(steps * cfg.time_step_s / (time.perf_counter() - t0))
        bare_cpu.append(steps * cfg.time_step_s / (time.process_time() - c0))
        contacts_bare.append(len(p.getContactPoints(bodyA=robot.body_id, physicsClientId=cid)))
        p.removeState(state, physicsClientId=cid)
    out = {
        "controller": backend,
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
        # the walk's own physics (wall time inside stepSimulation during the timed walk)
        "walk_physics_rtf_median": float(np.median(physics_rtf)),
        "walk_vs_own_physics": float(np.median(own_share)),
        "physics_us_per_step_walk": float(1e6 * cfg.time_step_s / np.median(physics_rtf)),
        "physics_us_per_step_bare": float(1e6 * cfg.time_step_s / np.median(bare_rtf)),
        "contacts_end_walk": float(np.median(contacts_walk)),
        "contacts_end_bare": float(np.median(contacts_bare)),
    }
    session.close()
    return out


def bench(args: argparse.Namespace) -> dict:
    """Walking and bare-stepping real-time factors per world (a dict for ``go2trav bench``)."""
    quick = bool(getattr(args, "quick", False))
    repeats = max(1, int(getattr(args, "repeats", 3)) if not quick else 1)
    steps = 1000 if quick else 5000
    worlds = ["flat"] if quick else ["flat", "paper_sim"]
    out = {}
    for w in worlds:
        out[w] = _measure(w, steps, repeats)
        out[w]["compiled"] = _measure(w, steps, repeats, backend="compiled")
    return out
