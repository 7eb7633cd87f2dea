"""Walk the exploration route with the pipeline live and measure the map (Delta tau).

Example::

    go2trav map --scenario paper_sim --model runs/train/model.pt --minutes 3 --out runs/map

The deployed model scores every patch of every frame (2 Hz); the robot-centred 15 x 15 m map
(0.1 m) is accumulated into a global map over the scenario. Writes ``OUT/map.npz`` (every
layer and the geometry), ``OUT/tau.png`` and one PNG per property layer (unknown in grey),
a Nav2 map_server pair ``OUT/traversability.pgm`` + ``.yaml`` of the cost 1 - tau (``--nav2-mode``
raw, the default, which map_server reads as graded costs; or trinary),
``OUT/report.md`` (per-surface tau) and ``OUT/summary.json`` with ``{"delta_tau",
"per_surface_tau", "frames", "ms_per_frame"}``. Delta tau follows the paper's protocol:
mapped cells inside ground-truth surfaces, excluding 0.2 m at borders, averaged within each
surface first (``--weights`` and ``--fusion-lambda`` change the fusion at query time).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from common.defaults import WALK_SPEED_M_S
from envs.go2.locomotion import ControllerConfig
from envs.session import Go2Session, SessionConfig
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.config import experiment_contacts, experiment_controller
from scripts.errors import UserError, load_scenario_arg, parse_weights_arg
from scripts.experiments.map_metrics import delta_tau
from scripts.io import write_json_atomic, write_text_atomic
from scripts.rollout import explore
from traversability.contacts.config import ContactTrackerConfig
from traversability.contacts.indicators import WEIGHT_PRESETS
from traversability.learning.regressor import TraversabilityModel
from traversability.mapping.global_map import GlobalTraversabilityMap
from traversability.mapping.gridmap import GridMapConfig
from traversability.mapping.map_export import export_nav2, export_pngs, load_nav2
from traversability.perception.backbones import make_backbone
from traversability.pipeline import PipelineConfig, TraversabilityPipeline

PAPER_DELTA_TAU_SIM = 0.2991
#: the map's temporal update rules (traversability.mapping.gridmap.TEMPORAL_MODES; "ema" is the paper's)
FUSION_CHOICES = ("ema", "variance", "distance", "variance_distance")
DEFAULT_FUSION = GridMapConfig().temporal  # "variance" (README "Fusion")


def add_fusion_arguments(parser: argparse.ArgumentParser) -> None:
    """``--fusion`` (the tree's ``map.temporal``) and ``--paper`` (= ``--fusion ema``), for map and trials."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument(
        "--fusion",
        choices=FUSION_CHOICES,
        default=DEFAULT_FUSION,
        help="temporal fusion of each map cell: ema (the paper's, alpha map.ema_alpha = 0.05), or a mean "
        "weighted by each observation's epistemic variance, its view distance, or both",
    )
    group.add_argument(
        "--paper",
        dest="fusion",
        action="store_const",
        const="ema",
        help="the paper's fusion: the EMA of each cell (alpha map.ema_alpha, default 0.05)",
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in name or scenario YAML path")
    parser.add_argument("--model", required=True, help="model.pt written by `go2trav train`")
    parser.add_argument("--minutes", type=float, required=True, help="simulated walking time, minutes")
    parser.add_argument("--seed", type=int, default=1, help="seed of the exploration route")
    parser.add_argument(
        "--speed",
        type=float,
        default=WALK_SPEED_M_S,
        help="walking speed on the route, m/s",
    )
    parser.add_argument(
        "--weights",
        default="sim",
        help="fusion weights: a preset (sim, real, slip) or five numbers (sim = the paper's w_sim)",
    )
    parser.add_argument("--fusion-lambda", type=float, default=None, help="lambda of q = mu - lambda sqrt(v)")
    parser.add_argument(
        "--max-range",
        type=float,
        default=None,
        help="map only patches within this distance of the camera, m (default: all)",
    )
    parser.add_argument(
        "--nav2-mode",
        choices=("raw", "trinary"),
        default="raw",
        help="map_server mode of traversability.yaml: raw keeps every cost, trinary reads mid costs as unknown",
    )
    add_fusion_arguments(parser)
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def measure_delta_tau(global_map, ground_truth, weights=None, fusion_lambda=None) -> dict:
    """Delta tau of a global map over the scenario, with per-surface means by name."""
    labels = ground_truth.label_raster(global_map.resolution_m)
    tau = global_map.tau(weights=weights, fusion_lambda=fusion_lambda)
    if labels.shape != tau.shape:
        raise ValueError(f"global map {tau.shape} does not cover the scenario grid {labels.shape}")
    fav = {i: bool(v) for i, v in enumerate(ground_truth.favorable_by_label)}
    res = delta_tau(tau, labels.astype(np.int64), fav, border_m=0.2, resolution_m=global_map.resolution_m)
    names = dict(enumerate(ground_truth.surface_names))
    return {
        "delta_tau": res.delta_tau,
        "tau_favorable": res.tau_favorable,
        "tau_unfavorable": res.tau_unfavorable,
        "per_surface_tau": {names[k]: v for k, v in res.per_surface.items()},
        "cells_per_surface": {names[k]: v for k, v in res.cells_per_surface.items()},
    }


def build_map(
    scenario,
    model_path: Path,
    minutes: float,
    seed: int,
    speed: float = WALK_SPEED_M_S,
    progress: bool = True,
    max_range_m: float | None = None,
    map_config=None,
    controller: ControllerConfig = ControllerConfig(),
    contacts: ContactTrackerConfig = ContactTrackerConfig(),
):
    """Walk with the pipeline live; returns (global_map, session ground truth, pipeline stats, rollout stats).

    ``map_config`` (a :class:`GridMapConfig`, e.g. the experiment tree's ``map``) sets the map's
    resolution, EMA and fusion defaults; None: the defaults."""
    model = TraversabilityModel.load(model_path)
    session = Go2Session(scenario, SessionConfig(controller=controller))
    gt = session.ground_truth
    pipeline = TraversabilityPipeline(
        make_backbone("texture"),
        model=model,
        robot_mass_kg=session.robot.total_mass,
        config=PipelineConfig(map=map_config or GridMapConfig(), map_max_range_m=max_range_m, contacts=contacts),
    )
    global_map = GlobalTraversabilityMap((0.0, 0.0), scenario.size, pipeline.map.resolution_m, pipeline.map.config)
    pipeline.on_map_update.append(global_map.absorb)
    session.reset()
    try:
        stats, _ = explore(session, pipeline, seed, minutes, speed, desc=f"map {scenario.name}", progress=progress)
    finally:
        session.close()
    return global_map, gt, pipeline.stats, stats


def _weights(text):
    return parse_weights_arg(text) if isinstance(text, str) else tuple(text)


#: flag dest -> (experiment-tree key, converter); the tree's ``map`` (ema_alpha, ...) builds the map
CONFIG_BINDINGS = {
    "scenario": ("scenario", None),
    "seed": ("seed", None),
    "weights": ("map.weights", _weights),
    "fusion": ("map.temporal", None),
}


def run(args: argparse.Namespace) -> int:
    if args.minutes <= 0:
        raise UserError(f"--minutes must be > 0, got {args.minutes}")
    model_path = Path(args.model)
    if not model_path.is_file():
        raise UserError(f"--model {args.model!r} does not exist (write one with `go2trav train`)")
    exp = getattr(args, "experiment", None)
    weights = list(exp.map.weights) if exp is not None else list(parse_weights_arg(args.weights))
    scenario = load_scenario_arg(exp.scenario if exp is not None else args.scenario)

    out = Path(args.out)
    global_map, gt, pstats, rstats = build_map(
        scenario,
        model_path,
        args.minutes,
        args.seed,
        args.speed,
        progress=not args.no_progress,
        max_range_m=args.max_range,
        map_config=exp.map if exp is not None else None,
        controller=experiment_controller(args),
        contacts=experiment_contacts(args),
    )
    m = measure_delta_tau(global_map, gt, weights, args.fusion_lambda)
    global_map.save_npz(out / "map.npz")
    export_pngs(global_map, out)
    _, nav2_yaml = export_nav2(global_map, out, "traversability", mode=args.nav2_mode)
    nav = load_nav2(nav2_yaml)
    mapped = np.isfinite(global_map.tau())
    nav2 = {
        "mode": args.nav2_mode,
        "mapped_cells": int(mapped.sum()),
        "read_as_cost": int((nav.occupancy[mapped] >= 0).sum()),
    }
    # Delta tau under every preset too (weights act at query time: same layers, no re-mapping)
    by_preset = {
        name: measure_delta_tau(global_map, gt, list(w), args.fusion_lambda)["delta_tau"]
        for name, w in WEIGHT_PRESETS.items()
    }
    summary = {
        "delta_tau": m["delta_tau"],
        "per_surface_tau": m["per_surface_tau"],
        "delta_tau_by_weights": by_preset,
        "frames": pstats.frames,
        "ms_per_frame": round(pstats.as_dict()["ms_per_frame"], 2),
        "tau_favorable": m["tau_favorable"],
        "tau_unfavorable": m["tau_unfavorable"],
        "cells_per_surface": m["cells_per_surface"],
        "sim_s": round(rstats.sim_s, 2),
        "wall_s": round(rstats.wall_s, 2),
        "falls": rstats.falls,
        "scenario": scenario.name,
        "model": str(model_path),
        "weights": weights,
        "fusion_lambda": args.fusion_lambda,
        "fusion": global_map.config.temporal,
        "nav2": nav2,
    }
    write_json_atomic(out / "summary.json", summary)
    rows = "\n".join(
        f"| {n} | {'favourable' if scenario.surfaces[n].favorable else 'unfavourable'} | "
        f"{scenario.surfaces[n].friction:g} | {v:.3f} | {m['cells_per_surface'][n]} |"
        for n, v in m["per_surface_tau"].items()
    )
    write_text_atomic(
        out / "report.md",
        (
            f"# Traversability map on `{scenario.name}`\n\n"
            f"Delta tau = E[tau | favourable] - E[tau | unfavourable] = **{m['delta_tau']:.4f}** "
            f"(paper, sim: {PAPER_DELTA_TAU_SIM}; fusion {global_map.config.temporal}); {pstats.frames} frames, "
            f"{summary['ms_per_frame']:.1f} ms per frame (backbone + association + regressor + map).\n\n"
            "| surface | class | friction | mean tau | cells |\n| --- | --- | --- | --- | --- |\n" + rows + "\n\n"
            "Delta tau under each weight preset (same map layers, fusion at query time): "
            + ", ".join(f"{k} {v:.4f}" for k, v in by_preset.items())
            + ".\n\n"
            f"Nav2 map `traversability.yaml` (mode {nav2['mode']}): map_server reads {nav2['read_as_cost']} of "
            f"{nav2['mapped_cells']} mapped cells as costs, the rest as unknown.\n"
        ),
    )
    print(f"Delta tau {m['delta_tau']:.4f} over {pstats.frames} frames; wrote {out}")
    return 0
