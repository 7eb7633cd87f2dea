"""One closed-loop navigation trial (paper, Sec. IV-D): perceive, map, plan, follow, measure.

The Go2 trots with the gait controller; the body camera feeds the traversability pipeline
at 2 Hz; the lattice planner replans on the global costmap (cost 1 - tau, unknown cells at
``unknown_cost``) at ``replan_hz`` or when the path becomes invalid; regulated pure pursuit
turns the path into velocity commands at 10 Hz. For ``clp`` and ``replay`` the continual
learner runs inline on the contacts the robot makes, and a promoted candidate is deployed
for the next frames.

Methods: ``offline`` (fixed model from ``train``), ``clp`` (gated continual learning),
``replay`` (continual learning, anchor gate off), ``naive`` (tau = 1 everywhere: the planner
sees no terrain), ``oracle`` (tau from the ground truth, known from the start).

Success (the paper's protocol): within ``max_time_s`` of sim time the robot stops within
0.2 m and 0.25 rad of the goal, without falling (a fall ends the trial: no intervention).
E_bad is the percentage of foot touchdowns whose contact point lies on unfavourable ground
truth; the share of time the base is above such ground is reported beside it.

:func:`run_trial` takes a picklable :class:`TrialSpec` and returns a JSON-ready dict, so a
process pool or Ray can run it unchanged.
"""

from __future__ import annotations

import functools
import math
import re
import time
import traceback
from dataclasses import asdict, dataclass

import numpy as np

METHODS = ("offline", "clp", "replay", "naive", "oracle")
LEARNED = ("offline", "clp", "replay")
ORACLE_UNFAVORABLE_TAU = 0.2


@dataclass(frozen=True)
class TrialSpec:
    scenario: str                      # built-in name or YAML path
    method: str
    trial: int = 0
    seed: int = 0
    model_path: str | None = None      # model.pt of a `go2trav train` run (learned methods)
    max_time_s: float = 180.0
    start_jitter_m: float = 0.05       # per-trial start perturbation (seeded); 0 = identical starts
    start_jitter_rad: float = 0.05
    replan_hz: float = 1.0
    command_hz: float = 10.0
    unknown_cost: float = 0.5
    cost_inflation_m: float = 0.2
    goal_tol_m: float = 0.2
    goal_tol_rad: float = 0.25
    final_rotate_m: float = 0.15       # within this of the goal, only turn in place to its heading
    switch_margin: float = 0.1         # a replan replaces a valid path only if >= 10 % cheaper
    record_path_every_s: float = 0.5
    weights: tuple[float, ...] | None = None   # fusion weights w_p (None: the map's default, w_sim)
    lethal_tau: float = 0.05                   # planning: tau below this is lethal

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is unknown; choose from {list(METHODS)}")
        if self.method in LEARNED and not self.model_path:
            raise ValueError(f"method {self.method!r} needs model_path (a model.pt from `go2trav train`)")


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def _better(costmap, new_path: np.ndarray, old_path: np.ndarray, pose: np.ndarray, margin: float) -> bool:
    """Whether ``new_path`` is cheaper than what is left of ``old_path`` by ``margin``, both charged
    on the current costmap; keeps the robot from flip-flopping between near-equal detours."""
    from planning.evaluate import path_cost_integral

    nearest = int(np.argmin(np.hypot(old_path[:, 0] - pose[0], old_path[:, 1] - pose[1])))
    rest = np.vstack([pose[None, :], old_path[nearest:]])
    old_cost = path_cost_integral(costmap, rest)
    return not math.isfinite(old_cost) or path_cost_integral(costmap, new_path) < (1.0 - margin) * old_cost


def _start_pose(spec: TrialSpec, scenario) -> tuple[float, float, float]:
    rng = np.random.default_rng([spec.seed, spec.trial])
    x, y, yaw = scenario.start
    dx, dy = rng.uniform(-1, 1, 2) * spec.start_jitter_m
    return float(x + dx), float(y + dy), float(yaw + rng.uniform(-1, 1) * spec.start_jitter_rad)


def _learner(spec: TrialSpec, model):
    """Continual learner for clp/replay: anchor = the train run's held-out test split; the
    candidate lr calibrated on its train / validation split (``traversability.lr_calibration``),
    as in ``go2trav stream``: the same ContinualConfig defaults and rule."""
    from dataclasses import replace
    from pathlib import Path

    from scripts.train import load_training_split
    from traversability.continual import ContinualLearner

    samples, tr, _va, te = load_training_split(Path(spec.model_path).parent)
    cfg = replace(_calibrated_continual(spec.model_path), variant=spec.method, mode="inline",
                  seed=spec.seed * 1000 + spec.trial)
    return ContinualLearner(model, samples[te].arrays, cfg, offline=samples[tr].arrays)


@functools.lru_cache(maxsize=4)
def _calibrated_continual(model_path: str):
    """ContinualConfig with the lr calibrated once per model (per process) on its train run's split."""
    from pathlib import Path

    from scripts.train import load_training_split
    from traversability.continual import ContinualConfig
    from traversability.lr_calibration import calibrated_config
    from traversability.regressor import TraversabilityModel

    samples, tr, va, _te = load_training_split(Path(model_path).parent)
    return calibrated_config(TraversabilityModel.load(model_path), samples[tr].arrays, samples[va].arrays,
                             ContinualConfig())[0]


def run_trial(spec: TrialSpec) -> dict:
    """Run one trial; a crash is returned as a failed trial with its error."""
    t_wall = time.perf_counter()
    try:
        out = _run(spec)
    except Exception as exc:  # the sweep goes on; the error is recorded
        out = {"success": False, "reason": "error", "error": f"{type(exc).__name__}: {exc}",
               "traceback": traceback.format_exc(limit=8)}
    out.update({"method": spec.method, "trial": spec.trial, "seed": spec.seed,
                "wall_s": round(time.perf_counter() - t_wall, 2), "spec": asdict(spec)})
    return out


def _run(spec: TrialSpec) -> dict:
    from envs.camera import CameraConfig
    from envs.scenario import load_scenario
    from envs.session import Go2Session, SessionConfig, yaw_of
    from planning.costmap import Costmap, CostmapConfig
    from planning.follower import FollowerConfig, RegulatedPurePursuit
    from planning.lattice import LatticeConfig, LatticePlanner, PlanningError
    from planning.primitives import generate_primitives
    from scripts.rollout import drive
    from traversability.features import make_backbone
    from traversability.global_map import GlobalTraversabilityMap
    from traversability.pipeline import TraversabilityPipeline
    from traversability.regressor import TraversabilityModel

    scenario = load_scenario(spec.scenario)
    learned = spec.method in LEARNED
    session = Go2Session(scenario, SessionConfig(camera=CameraConfig() if learned else None))
    gt = session.ground_truth
    res = 0.1
    walls = gt.wall_raster(res)
    cm_cfg = CostmapConfig(unknown_cost=spec.unknown_cost, cost_inflation_m=spec.cost_inflation_m,
                           lethal_tau=spec.lethal_tau)
    primitives = generate_primitives(res, 0.5, "diff", 16)
    planner_cfg = LatticeConfig(max_planning_time_s=2.0)
    follower = RegulatedPurePursuit(FollowerConfig())
    goal = np.asarray(scenario.goal, dtype=float)

    learner = global_map = None
    model = TraversabilityModel.load(spec.model_path) if learned else None
    # without a model the pipeline only tracks contacts (no camera: no frames, no map)
    pipeline = TraversabilityPipeline(make_backbone("texture"), model, robot_mass_kg=session.robot.total_mass)
    if learned:
        global_map = GlobalTraversabilityMap((0.0, 0.0), scenario.size, res, pipeline.map.config)
        pipeline.on_map_update.append(global_map.absorb)
        if spec.method in ("clp", "replay"):
            learner = _learner(spec, model)
    else:
        fav = gt.favorable_raster(res)
        tau_fixed = np.where(fav, 1.0, ORACLE_UNFAVORABLE_TAU) if spec.method == "oracle" else np.ones(fav.shape)

    def costmap_now() -> Costmap:
        tau = global_map.tau(weights=spec.weights) if learned else tau_fixed
        return Costmap.from_tau(tau, (0.0, 0.0), res, cm_cfg, lethal=walls)

    session.reset(_start_pose(spec, scenario))
    path: np.ndarray | None = None
    plan_ms: list[float] = []
    replans = failed_plans = 0
    plan_failures: dict[str, int] = {}
    next_replan = 0.0
    rec = {"next_s": 0.0, "ticks": 0, "bad_ticks": 0, "trajectory": [], "success": False}
    planner = None if learned else LatticePlanner(costmap_now(), primitives, planner_cfg)

    def command(t: float, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        """Goal check, replanning (1 Hz or when the path turns invalid) and path following."""
        nonlocal path, planner, next_replan, replans, failed_plans
        pose = np.array([x, y, yaw])
        d_goal = math.hypot(*(goal[:2] - pose[:2]))
        # goal checker: inside both tolerances ends the trial (as Nav2's goal checker does)
        if d_goal <= spec.goal_tol_m and abs(_wrap(goal[2] - pose[2])) <= spec.goal_tol_rad:
            rec["success"] = True
            return 0.0, 0.0, 0.0
        invalid = path is not None and planner is not None and bool(
            planner.costmap.pose_lethal(path[:, 0], path[:, 1], path[:, 2]).any())
        if d_goal > spec.final_rotate_m and (t + 1e-9 >= next_replan or path is None or invalid):
            next_replan = t + 1.0 / spec.replan_hz
            if learned:
                planner = LatticePlanner(costmap_now(), primitives, planner_cfg)
            try:
                result = planner.plan(pose, goal)
                plan_ms.append(result.plan_ms)
                replans += 1
                if result.found and len(result.poses):
                    new_path = result.poses
                    if np.hypot(*(new_path[-1, :2] - goal[:2])) > 1e-3:
                        # the search stops within its goal tolerance: finish at the goal itself
                        new_path = np.vstack([new_path, goal[None, :]])
                    if path is None or invalid or _better(planner.costmap, new_path, path, pose, spec.switch_margin):
                        path = new_path
                else:
                    failed_plans += 1
                    plan_failures[result.status] = plan_failures.get(result.status, 0) + 1
            except PlanningError as exc:
                failed_plans += 1
                key = re.sub(r"\s*\([^)]*\)", "", str(exc)).split(":")[0][:60]   # drop coordinates
                plan_failures[key] = plan_failures.get(key, 0) + 1
        if d_goal <= spec.final_rotate_m:
            # inside the position tolerance: turn in place to the goal heading instead of
            # replanning a loop to approach it again (a rotate-to-goal-heading behaviour)
            return 0.0, 0.0, float(np.clip(2.0 * _wrap(goal[2] - pose[2]), -0.8, 0.8))
        return follower.command(pose, path) if path is not None else (0.0, 0.0, 0.0)

    def on_samples(samples) -> None:
        for smp in samples:
            learner.observe(smp.descriptor, smp.y, smp.c, f"trial-{spec.trial}", smp.touchdown_s)
        pipeline.set_model(learner.deployed)   # a promoted candidate serves the next frames

    def on_tick(state) -> None:
        x, y = float(state.base_pos[0]), float(state.base_pos[1])
        rec["ticks"] += 1
        rec["bad_ticks"] += not gt.favorable_at(x, y)
        if state.stamp_s >= rec["next_s"]:
            rec["trajectory"].append((round(x, 3), round(y, 3)))
            rec["next_s"] += spec.record_path_every_s

    stats = drive(session, pipeline, command, spec.max_time_s, on_samples=on_samples if learner else None,
                  stop=lambda _s: rec["success"], command_hz=spec.command_hz, recover_falls=False, on_tick=on_tick)
    reason = "success" if rec["success"] else "fall" if stats.falls else "timeout"
    touchdown_fav = [bool(gt.favorable_at(x, y)) for x, y in stats.touchdowns]
    trajectory, ticks, bad_ticks, length = rec["trajectory"], rec["ticks"], rec["bad_ticks"], stats.path_length_m
    s = session.state
    pose = np.array([s.base_pos[0], s.base_pos[1], yaw_of(s)])
    trajectory.append((round(float(pose[0]), 3), round(float(pose[1]), 3)))
    n_td = len(touchdown_fav)
    out = {
        "success": reason == "success", "reason": reason, "time_s": round(session.time_s, 3),
        "path_length_m": round(length, 3),
        "e_bad_pct": 100.0 * (n_td - sum(touchdown_fav)) / n_td if n_td else 0.0,
        "bad_time_pct": 100.0 * bad_ticks / ticks if ticks else 0.0,
        "touchdowns": n_td, "falls": session.falls, "replans": replans, "failed_plans": failed_plans,
        "plan_failures": plan_failures,
        "plan_ms": {"median": float(np.median(plan_ms)) if plan_ms else None,
                    "max": float(np.max(plan_ms)) if plan_ms else None},
        "final_pos_err_m": round(float(math.hypot(*(goal[:2] - pose[:2]))), 4),
        "final_yaw_err_rad": round(abs(_wrap(goal[2] - pose[2])), 4),
        "trajectory": trajectory,
    }
    if learner is not None:
        out["continual"] = {k: int(v) for k, v in learner.counts.items()}
    if global_map is not None:
        out["_tau"] = global_map.tau(weights=spec.weights)
    session.close()
    return out
