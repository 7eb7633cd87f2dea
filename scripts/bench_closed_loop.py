"""Benchmark: the closed loop (camera 2 Hz, pipeline, map, replanning 1 Hz) beside its ceilings.

One ``offline`` trial of :mod:`scripts.closed_loop` on ``paper_sim``: the Go2 trots along
the lattice path, the body camera renders at 2 Hz, the traversability pipeline (texture
backbone, association, regression, local and global map) runs on every frame, and the
planner replans at 1 Hz on the global costmap (a new :class:`LatticePlanner` per replan,
as the trial does). The model is ``bench env``'s fresh, untrained regressor (seeded weights,
scalers fitted on seeded random descriptors): the loop's cost does not depend on what the
model predicts, and the benchmark needs no training run. Beside it, in the same process
and world, controller-only walking and bare ``stepSimulation`` (``bench locomotion``'s
measurement). Real-time factors are sim s / wall s and sim s / CPU s of this process
(the CPU figure is the one to read on a shared machine); ``*_vs_bare`` are the ratios to
bare stepping measured in the same run (a robot folded onto the ground: about twice a walking
step's physics, see :mod:`scripts.bench_locomotion`; ``walk_physics_rtf_median`` is the walk's
own physics). The loop's measured shares of its drive loop:
``perception_share`` (rendering and the frame pipeline; ``render_share`` and
``frame_pipeline_share`` are its two parts, timed by the camera and by the pipeline: the first is
the simulated camera, the second the features, association, regression and map updates that a
robot would run), ``replanning_share`` (every planning
request with its costmap and planner) and ``physics_share`` (``stepSimulation``); the rest is
the controller, the robot's state reads and the contact tracker. The trial and the walking
beside it use the tree's controller (``--controller``; the reference by default).
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import tempfile
import time
from pathlib import Path


def bench(args: argparse.Namespace) -> dict:
    """Closed-loop, walking-only and bare-stepping real-time factors (a dict for ``go2trav bench``)."""
    from scripts.bench_env import _random_model
    from scripts.bench_locomotion import _measure
    from scripts.closed_loop import TrialSpec, run_trial
    from scripts.config import ExperimentConfig, experiment_contacts, experiment_controller, override

    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    sim_s = 10.0 if quick else 30.0
    backend = experiment_controller(args).backend
    loops = []
    with tempfile.TemporaryDirectory() as tmp:
        model_path = str(_random_model(Path(tmp) / "model.pt"))
        for k in range(repeats):
            # lethal_tau 0: an untrained model marks no cell lethal, so the robot walks and replans
            exp = override(
                ExperimentConfig(),
                {
                    "scenario": "paper_sim",
                    "seed": 0,
                    "trials.max_time_s": sim_s,
                    "costmap.lethal_tau": 0.0,
                    "controller.backend": backend,
                },
            )
            exp = dataclasses.replace(exp, contacts=experiment_contacts(args))  # the tree's tracker
            spec = TrialSpec("offline", trial=k, model_path=model_path, experiment=exp)
            t0, c0 = time.perf_counter(), time.process_time()
            out = run_trial(spec)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if out.get("reason") == "error":
                raise RuntimeError(f"closed-loop trial failed: {out.get('error')}")
            sim = float(out["time_s"])
            plan_med = out["plan_ms"]["median"] or 0.0
            loops.append(
                {
                    "sim_s": sim,
                    "wall_s": round(wall, 3),
                    "cpu_s": round(cpu, 3),
                    "rtf_wall": sim / wall,
                    "rtf_cpu": sim / cpu,
                    "replans": out["replans"],
                    "plan_ms_median": plan_med,
                    # replans x median plan time: the search's share of the loop's wall time
                    "planning_share_est": out["replans"] * plan_med * 1e-3 / wall,
                    # measured: every planning request with its costmap and planner, share of the drive loop
                    "replanning_share": out["replan_ms"]["share_of_loop"],
                    # measured: camera rendering and the pipeline's frame updates, share of the drive loop
                    "perception_share": out["perception_s"]["share_of_loop"],
                    # the same, split: the simulated camera (TinyRenderer) and the pipeline's own work
                    "render_share": out["perception_s"]["render_share_of_loop"],
                    "frame_pipeline_share": out["perception_s"]["frame_pipeline_share_of_loop"],
                    # measured: the physics steps (stepSimulation), share of the drive loop
                    "physics_share": out["physics_s"]["share_of_loop"],
                }
            )
    steps = 1000 if quick else 5000
    base = _measure("paper_sim", steps, repeats, backend=backend)
    rtf = statistics.median(r["rtf_wall"] for r in loops)
    shares = ("replanning_share", "perception_share", "render_share", "frame_pipeline_share", "physics_share")
    rtf_cpu = statistics.median(r["rtf_cpu"] for r in loops)
    bare, bare_cpu = base["bare_step_rtf_median"], base["bare_step_rtf_cpu_median"]
    return {
        "scenario": "paper_sim",
        "controller": backend,
        "camera_hz": 2.0,
        "replan_hz": 1.0,
        "repeats": repeats,
        "loops": loops,
        "closed_loop_rtf_median": round(rtf, 3),
        "closed_loop_rtf_cpu_median": round(rtf_cpu, 3),
        **{f"{k}_median": round(statistics.median(r[k] for r in loops), 4) for k in shares},
        "walk_rtf_median": round(base["walk_rtf_median"], 3),
        # the walk's own physics (bench locomotion's walk_physics_*): the ceiling of a faster controller
        "walk_physics_rtf_median": round(base["walk_physics_rtf_median"], 3),
        "bare_step_rtf_median": round(bare, 3),
        "walk_rtf_cpu_median": round(base["walk_rtf_cpu_median"], 3),
        "bare_step_rtf_cpu_median": round(bare_cpu, 3),
        "closed_loop_vs_bare": round(rtf / bare, 4),
        "walk_vs_bare": round(base["walk_rtf_median"] / bare, 4),
        "closed_loop_vs_bare_cpu": round(rtf_cpu / bare_cpu, 4),
        "walk_vs_bare_cpu": round(base["walk_vs_bare_cpu"], 4),
        "target_closed_loop_rtf": 6.0,
    }
