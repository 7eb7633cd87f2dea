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
import time
import traceback
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from common.angles import wrap_angle
from envs.go2.camera import CameraConfig
from envs.session import Go2Session, SessionConfig, yaw_of
from envs.world.scenario import load_scenario
from planning.costmap import Costmap, oracle_costmap
from planning.navigator import Navigator
from scripts.closed_loop_methods import LEARNED, METHODS  # noqa: F401  (re-exported)
from scripts.config import ExperimentConfig
from scripts.recording import RecordingCallback, trial_observer
from scripts.rollout import ContinualCallback, TrajectoryCallback, drive
from scripts.train import load_training_split
from traversability.continual.config import ContinualConfig
from traversability.continual.learner import ContinualLearner
from traversability.continual.lr_calibration import calibrated_config
from traversability.learning.regressor import TraversabilityModel
from traversability.mapping.global_map import GlobalTraversabilityMap
from traversability.perception.backbones import make_backbone
from traversability.pipeline import PipelineConfig, TraversabilityPipeline

ORACLE_UNFAVORABLE_TAU = 0.2


@dataclass(frozen=True)
class TrialSpec:
    """One trial: which method, which trial of the sweep, and the experiment tree it runs with (picklable).

    From the tree: ``scenario``, ``seed``, ``trials`` (time limit, start jitter, command and
    path-recording rates), ``navigator``, ``costmap``, ``map`` (whose weights fuse the learned
    methods' tau) and ``continual`` (clp / replay; variant, mode and seed are set per trial)."""

    method: str
    trial: int = 0
    model_path: str | None = None  # model.pt of a `go2trav train` run (learned methods)
    experiment: ExperimentConfig = ExperimentConfig()
    record: tuple[str, ...] = ()  # "mcap" and/or "video" (scripts/recording.py)
    record_dir: str | None = None  # the recordings' folder (the trials' --out)

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method {self.method!r} is unknown; choose from {list(METHODS)}")
        if self.method in LEARNED and not self.model_path:
            raise ValueError(f"method {self.method!r} needs model_path (a model.pt from `go2trav train`)")

    @property
    def seed(self) -> int:
        return self.experiment.seed


def _start_pose(spec: TrialSpec, scenario) -> tuple[float, float, float]:
    rng = np.random.default_rng([spec.seed, spec.trial])
    x, y, yaw = scenario.start
    tc = spec.experiment.trials
    dx, dy = rng.uniform(-1, 1, 2) * tc.start_jitter_m
    return float(x + dx), float(y + dy), float(yaw + rng.uniform(-1, 1) * tc.start_jitter_rad)


def _learner(spec: TrialSpec, model):
    """Continual learner for clp/replay: anchor = the train run's held-out test split; the
    candidate lr calibrated on its train / validation split (``traversability.continual.lr_calibration``),
    as in ``go2trav stream``: the experiment tree's ContinualConfig and the same rule."""

    anchor, sets = learner_sets(spec.model_path)
    cfg = replace(
        _calibrated_continual(spec.model_path, spec.experiment.continual),
        variant=spec.method,
        mode="inline",
        seed=spec.seed * 1000 + spec.trial,
    )
    return ContinualLearner(model, anchor, cfg, **sets)


def learner_sets(model_path) -> tuple[tuple, dict]:
    """(anchor, {offline, selection}) of a continual learner from the model's train run: the
    held-out test split, the fit split it replays and the model-selection split refits stop on."""
    samples, tr, va, te = load_training_split(Path(model_path).parent)
    return samples[te].arrays, {"offline": samples[tr].arrays, "selection": samples[va].arrays}


@functools.lru_cache(maxsize=4)
def _calibrated_continual(model_path: str, base: ContinualConfig) -> ContinualConfig:
    """``base`` with the lr calibrated once per model (per process) on its train run's split."""
    samples, tr, va, _te = load_training_split(Path(model_path).parent)
    return calibrated_config(TraversabilityModel.load(model_path), samples[tr].arrays, samples[va].arrays, base)[0]


def _observer(spec: TrialSpec, pipeline, global_map, gt, shape):
    """The trial's recorders (``--record mcap``, ``--video``), or None; they see the tau the planner uses."""
    if not spec.record or not spec.record_dir:
        return None
    exp = spec.experiment
    res = exp.map.resolution_m
    if global_map is not None:

        def tau_now() -> np.ndarray:
            return global_map.tau(weights=exp.map.weights)
    else:
        fixed = (
            np.where(gt.favorable_raster(res), 1.0, ORACLE_UNFAVORABLE_TAU)
            if spec.method == "oracle"
            else np.ones(shape)
        )

        def tau_now() -> np.ndarray:
            return fixed

    return trial_observer(spec.record_dir, spec.record, f"{spec.method}_trial{spec.trial}", pipeline, tau_now, res)


def _perception(session, render_s0: float, pipeline: TraversabilityPipeline, stats) -> dict:
    """Rendering (the camera's timer) and the frame updates (the trial's pipeline times each one),
    in seconds and as shares of the loop: together, and each (the simulated camera apart from the
    features, association, regression and map updates a robot would run)."""
    render_s = (session.camera.render_s - render_s0) if session.camera is not None else 0.0
    frame_s = float(np.sum(pipeline.stats.frame_ms)) * 1e-3
    return {
        "render": round(render_s, 4),
        "frame_pipeline": round(frame_s, 4),
        "share_of_loop": _share_of_loop(render_s + frame_s, stats),
        "render_share_of_loop": _share_of_loop(render_s, stats),
        "frame_pipeline_share_of_loop": _share_of_loop(frame_s, stats),
    }


def _share_of_loop(seconds: float, stats) -> float | None:
    """``seconds`` as a share of the drive loop's wall time."""
    return seconds / stats.wall_s if stats.wall_s > 0 else None


def run_trial(spec: TrialSpec, learner: ContinualLearner | None = None) -> dict:
    """Run one trial; a crash is returned as a failed trial with its error. ``learner`` (clp /
    replay): a continual learner carried over from earlier trials (``go2trav campaign``); it
    serves from the start and goes on learning in place. Default: a fresh one from the model."""
    t_wall = time.perf_counter()
    try:
        out = _run(spec, learner)
    except Exception as exc:  # the sweep goes on; the error is recorded
        out = {
            "success": False,
            "reason": "error",
            "error": f"{type(exc).__name__}: {exc}",
            "traceback": traceback.format_exc(limit=8),
        }
    out.update(
        {
            "method": spec.method,
            "trial": spec.trial,
            "seed": spec.seed,
            "wall_s": round(time.perf_counter() - t_wall, 2),
            "spec": asdict(spec),
        }
    )
    return out


def _run(spec: TrialSpec, learner: ContinualLearner | None = None) -> dict:

    exp = spec.experiment
    scenario = load_scenario(exp.scenario)
    learned = spec.method in LEARNED
    if learned:
        import torch

        # a trial is one core's work (workers run side by side): torch's intra-op threads
        # only contend with the simulation and the other workers (profile: docs/performance.md)
        torch.set_num_threads(1)
    session = Go2Session(scenario, SessionConfig(camera=CameraConfig() if learned else None, controller=exp.controller))
    gt = session.ground_truth
    res = exp.map.resolution_m
    walls = gt.wall_raster(res)
    weights = exp.map.weights

    global_map = None
    model = TraversabilityModel.load(spec.model_path) if learned else None
    if learner is not None:  # a carried learner's deployed model serves from the first frame
        model = learner.deployed
    # without a model the pipeline only tracks contacts (no camera: no frames, no map)
    pipeline = TraversabilityPipeline(
        make_backbone("texture"),
        model,
        PipelineConfig(map=exp.map, association_views=exp.trials.association_views, contacts=exp.contacts),
        robot_mass_kg=session.robot.total_mass,
    )
    if learned:
        global_map = GlobalTraversabilityMap((0.0, 0.0), scenario.size, res, pipeline.map.config)
        pipeline.on_map_update.append(global_map.absorb)
        if spec.method in ("clp", "replay") and learner is None:
            learner = _learner(spec, model)

        def costmap() -> Costmap:
            return Costmap.from_tau(global_map.tau(weights=weights), (0.0, 0.0), res, exp.costmap, lethal=walls)
    elif spec.method == "oracle":
        costmap = oracle_costmap(gt.favorable_raster(res), walls, res, ORACLE_UNFAVORABLE_TAU, exp.costmap)
    else:  # naive: the planner sees no terrain
        costmap = Costmap.from_tau(np.ones(walls.shape), (0.0, 0.0), res, exp.costmap, lethal=walls)

    session.reset(_start_pose(spec, scenario))
    navigator = Navigator(exp.navigator, scenario.goal, costmap, resolution_m=res)
    goal = navigator.goal
    trajectory = TrajectoryCallback(exp.trials.record_path_every_s)
    callbacks = [trajectory] + ([ContinualCallback(learner, pipeline, f"trial-{spec.trial}")] if learner else [])
    observer = _observer(spec, pipeline, global_map, gt, walls.shape)
    if observer is not None:
        callbacks.append(RecordingCallback(observer, navigator))
    render_s0 = session.camera.render_s if session.camera is not None else 0.0
    physics_s0 = session.robot.physics_s
    try:
        stats = drive(
            session,
            pipeline,
            lambda t, x, y, yaw: navigator.command(t, (x, y, yaw)),
            exp.trials.max_time_s,
            stop=lambda _s: navigator.succeeded,
            command_hz=exp.trials.command_hz,
            recover_falls=False,
            callbacks=callbacks,
            favorable_at=gt.favorable_at,
        )
    except BaseException:
        if observer is not None:
            observer.discard()  # a crashed or interrupted trial leaves no half-written recording
        raise
    physics_s = session.robot.physics_s - physics_s0
    reason = "success" if navigator.succeeded else "fall" if stats.falls else "timeout"
    s = session.state
    pose = np.array([s.base_pos[0], s.base_pos[1], yaw_of(s)])
    path = trajectory.points + [(round(float(pose[0]), 3), round(float(pose[1]), 3))]
    exposure = stats.exposure
    nav = navigator.stats
    out = {
        "success": reason == "success",
        "reason": reason,
        "time_s": round(session.time_s, 3),
        "path_length_m": round(exposure.path_length_m, 3),
        "e_bad_pct": exposure.e_bad_pct,
        "bad_time_pct": exposure.bad_time_pct,
        "touchdowns": exposure.touchdowns,
        "falls": session.falls,
        "replans": nav.replans,
        "failed_plans": nav.failed_plans,
        "plan_failures": nav.failure_counts(),
        "recoveries": nav.recovery_counts(),
        "plan_ms": {
            "median": float(np.median(nav.plan_ms)) if nav.plan_ms else None,
            "max": float(np.max(nav.plan_ms)) if nav.plan_ms else None,
        },
        # every planning request with what it builds (costmap, planner), as a share of the drive loop
        "replan_ms": {
            "median": float(np.median(nav.replan_ms)) if nav.replan_ms else None,
            "total": float(np.sum(nav.replan_ms)),
            "share_of_loop": _share_of_loop(float(np.sum(nav.replan_ms)) * 1e-3, stats),
        },
        # the camera's rendering and the pipeline's frame updates, as a share of the drive loop
        "perception_s": _perception(session, render_s0, pipeline, stats),
        # the physics steps (stepSimulation), as a share of the drive loop
        "physics_s": {"total": round(physics_s, 4), "share_of_loop": _share_of_loop(physics_s, stats)},
        "final_pos_err_m": round(float(math.hypot(*(goal[:2] - pose[:2]))), 4),
        "final_yaw_err_rad": round(abs(wrap_angle(goal[2] - pose[2])), 4),
        "trajectory": path,
    }
    if observer is not None:
        out["recordings"] = observer.close()
    if learner is not None:
        out["continual"] = {k: int(v) for k, v in learner.counts.items()}
    if global_map is not None:
        out["_tau"] = global_map.tau(weights=weights)
    session.close()
    return out
