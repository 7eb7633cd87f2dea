"""Plan a path on a traversability costmap (lattice, BIT*, RRT* or AORRTC) and write path, figure and summary.

Costmaps come from a scenario's ground truth (``--scenario S --oracle``: tau 1.0 on
favourable surfaces, ``--unfavorable-tau`` (0.2) on the others, walls lethal) or from an
npz file (``--costmap MAP.npz`` with keys ``tau``, ``origin_xy``, ``resolution_m`` and
optional ``lethal``; arrays indexed [ix, iy]). Start and goal default to the scenario's.

Writes ``DIR/path.json`` (poses, cost, length, status), ``DIR/plan.png`` and
``DIR/summary.json`` with ``status``, ``cost``, ``length_m``, ``plan_ms``, ``expansions``
and ``bad_fraction`` (share of the path's length over unfavourable ground truth; null
without a scenario).

Example::

    go2trav plan --scenario paper_sim --oracle --planner lattice --out runs/plan
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from envs.world.groundtruth import GroundTruth
from envs.world.scenario import load_scenario
from planning.costmap import Costmap, CostmapConfig
from planning.costmap import oracle_costmap as oracle_costmap_from_rasters
from planning.evaluate import bad_fraction
from planning.lattice import LatticeConfig, LatticePlanner, PlanningError
from planning.primitives import generate_primitives, load_nav2_primitives
from planning.sampling import SamplingConfig, SamplingPlanner
from scripts.argcheck import DEFAULT_SCENARIO, check_pose
from scripts.config import TRIAL_COSTMAP
from scripts.errors import UserError
from scripts.io import save_figure_atomic, write_json_atomic

PLANNER_NAMES = ("lattice", "bitstar", "rrtstar", "aorrtc")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_argument_group("costmap source")
    src.add_argument(
        "--scenario", help=f"built-in scenario name or YAML path (--oracle: {DEFAULT_SCENARIO} when not given)"
    )
    src.add_argument("--oracle", action="store_true", help="costmap from the scenario's ground truth")
    src.add_argument("--costmap", help="npz file with tau, origin_xy, resolution_m (and optional lethal)")
    src.add_argument("--resolution", type=float, default=0.1, help="oracle costmap cell size (m)")
    src.add_argument("--unfavorable-tau", type=float, default=0.2, help="oracle tau of unfavourable ground")
    parser.add_argument("--start", help="x,y,yaw (default: the scenario's start)")
    parser.add_argument("--goal", help="x,y,yaw (default: the scenario's goal)")
    parser.add_argument(
        "--planner",
        choices=PLANNER_NAMES,
        default="lattice",
        help="SMAC-style lattice planner, or an OMPL sampling baseline",
    )
    prim = parser.add_argument_group("lattice primitives")
    prim.add_argument("--primitives", help="Nav2 lattice JSON file (default: generate for the map)")
    prim.add_argument(
        "--motion-model",
        choices=("diff", "omni", "ackermann"),
        default="diff",
        help="motion model of the generated primitives",
    )
    prim.add_argument("--turning-radius", type=float, default=0.5, help="metres")
    prim.add_argument(
        "--headings", type=int, default=16, choices=(4, 8, 16), help="heading bins of the generated primitives"
    )
    cost = parser.add_argument_group("costmap (the same defaults as `go2trav trials`)")
    cost.add_argument(
        "--cost-inflation",
        type=float,
        default=TRIAL_COSTMAP.cost_inflation_m,
        help="each cell takes the highest cost within this radius, m (a costmap: section of "
        "--config that sets cost_inflation_m wins)",
    )
    cost.add_argument(
        "--lethal-tau",
        type=float,
        default=TRIAL_COSTMAP.lethal_tau,
        help="tau below this is lethal (a costmap: section of --config that sets lethal_tau wins)",
    )
    parser.add_argument("--time-limit", type=float, default=1.0, help="seconds for sampling planners")
    parser.add_argument("--config", help="YAML with optional sections costmap:, lattice:, sampling:")
    parser.add_argument("--out", required=True, help="output folder")


def parse_pose(text: str, name: str) -> tuple[float, float, float]:
    """``"x,y,yaw"`` -> three floats; a :class:`UserError` naming ``--name`` otherwise."""
    return check_pose(f"--{name}", text)


def oracle_costmap(scenario: Any, resolution_m: float, unfavorable_tau: float = 0.2, config: Any = None):
    """Costmap from a scenario's ground truth: tau 1 favourable, ``unfavorable_tau`` elsewhere, walls lethal."""
    gt = GroundTruth(scenario)
    return oracle_costmap_from_rasters(
        gt.favorable_raster(resolution_m), gt.wall_raster(resolution_m), resolution_m, unfavorable_tau, config
    ), gt


def make_planner(name: str, costmap: Any, sections: dict, args: argparse.Namespace):
    """The planner object for ``name`` (lattice or a sampling baseline)."""
    if name == "lattice":
        if args.primitives:
            prims = load_nav2_primitives(args.primitives)
        else:
            try:
                prims = generate_primitives(costmap.resolution_m, args.turning_radius, args.motion_model, args.headings)
            except ValueError as exc:
                raise UserError(f"--turning-radius {args.turning_radius:g}: {exc}") from None
        return LatticePlanner(costmap, prims, LatticeConfig.from_dict(sections.get("lattice")))
    data = dict(sections.get("sampling") or {})
    data.setdefault("planner", name)
    data.setdefault("time_limit_s", args.time_limit)
    data.setdefault("turning_radius_m", args.turning_radius)
    data.setdefault(
        "state_space", "se2" if args.motion_model == "omni" else ("reeds_shepp" if name == "aorrtc" else "dubins")
    )  # AORRTC needs a symmetric space
    return SamplingPlanner(costmap, SamplingConfig.from_dict(data))


def plot_plan(costmap: Any, poses: Any, start: Any, goal: Any, title: str):
    """Figure of the costmap (cost grey, lethal black) with the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, x1, y0, y1 = costmap.extent
    img = np.where(costmap.lethal, np.nan, costmap.cost).T
    fig, ax = plt.subplots(figsize=(8, 8 * (y1 - y0) / max(x1 - x0, 1e-9) + 0.8))
    cmap = plt.get_cmap("viridis").with_extremes(bad="black")
    im = ax.imshow(img, origin="lower", extent=(x0, x1, y0, y1), cmap=cmap, vmin=0, vmax=1)
    fig.colorbar(im, ax=ax, fraction=0.03, label="cost 1 - tau")
    if len(poses):
        ax.plot(poses[:, 0], poses[:, 1], "r-", lw=2, label="path")
    for p, c, lab in ((start, "w", "start"), (goal, "m", "goal")):
        ax.plot(p[0], p[1], "o", color=c, mec="k", label=lab)
        ax.arrow(p[0], p[1], 0.6 * math.cos(p[2]), 0.6 * math.sin(p[2]), color=c, width=0.05)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8)
    return fig


def run(args: argparse.Namespace) -> int:
    if bool(args.oracle) == bool(args.costmap):
        raise UserError("give exactly one of --oracle (with --scenario) or --costmap MAP.npz")
    if args.oracle and not args.scenario:
        args.scenario = DEFAULT_SCENARIO
    sections: dict = {}
    if args.config:
        with open(args.config, "r", encoding="utf-8") as fh:
            sections = yaml.safe_load(fh) or {}
        bad = sorted(k for k, v in sections.items() if v is not None and not isinstance(v, dict))
        if bad:
            raise UserError(f"--config {args.config}: section(s) {bad} must be mappings")
        unknown = sorted(set(sections) - {"costmap", "lattice", "sampling"})
        if unknown:
            raise UserError(f"{args.config}: unknown section(s) {unknown}; use costmap, lattice, sampling")
    try:
        cm_cfg = CostmapConfig.from_dict(
            {"cost_inflation_m": args.cost_inflation, "lethal_tau": args.lethal_tau, **(sections.get("costmap") or {})}
        )
        scenario = gt = None
        if args.scenario:
            scenario = load_scenario(args.scenario)
        if args.oracle:
            costmap, gt = oracle_costmap(scenario, args.resolution, args.unfavorable_tau, cm_cfg)
        else:
            if not Path(args.costmap).is_file():
                raise UserError(f"--costmap {args.costmap!r}: no such file")
            costmap = Costmap.load_npz(args.costmap, cm_cfg)
            if scenario is not None:
                gt = GroundTruth(scenario)
        if args.start:
            start = parse_pose(args.start, "start")
        elif scenario is not None:
            start = tuple(scenario.start)
        else:
            raise UserError("--start is required without --scenario")
        if args.goal:
            goal = parse_pose(args.goal, "goal")
        elif scenario is not None:
            goal = tuple(scenario.goal)
        else:
            raise UserError("--goal is required without --scenario")
        planner = make_planner(args.planner, costmap, sections, args)
        result = planner.plan(start, goal)
    except (PlanningError, ValueError) as exc:
        raise UserError(str(exc)) from None
    bad = None
    if gt is not None and result.found:
        bad = bad_fraction(result.poses, gt.favorable_at)
    out = Path(args.out)
    write_json_atomic(
        out / "path.json",
        {
            "planner": args.planner,
            "status": result.status,
            "reason": result.reason,
            "start": list(start),
            "goal": list(goal),
            "cost": result.cost if result.found else None,
            "length_m": result.length_m,
            "poses": np.round(result.poses, 5),
        },
    )
    summary = {
        "status": result.status,
        "cost": result.cost if result.found else None,
        "length_m": result.length_m,
        "plan_ms": round(result.plan_ms, 3),
        "expansions": result.expansions,
        "bad_fraction": bad,
    }
    write_json_atomic(out / "summary.json", summary)
    title = f"{args.planner}: {result.status}, L = {result.length_m:.2f} m, {result.plan_ms:.0f} ms"
    save_figure_atomic(plot_plan(costmap, result.poses, start, goal, title), out / "plan.png")
    print(
        f"{args.planner}: {result.status} ({result.reason}); cost {summary['cost']}, "
        f"length {result.length_m:.2f} m, {result.plan_ms:.1f} ms, bad_fraction {bad}; wrote {out}"
    )
    return 0 if result.found else 1
