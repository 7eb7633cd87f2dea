"""Build a scenario's world and write its pictures and a summary.

Example::

    go2trav world --scenario paper_sim --out runs/world_paper_sim

Writes ``OUT/topdown.png`` (surfaces coloured, start and goal marked, legend with
frictions, elevation contours), ``OUT/view.png`` (a camera image rendered from above the
start, looking toward the goal) and ``OUT/summary.json``
(``{"scenario", "size", "surfaces": {name: {"friction", "favorable", "area_m2"}}, "build_s"}``).
``--scenario`` takes a built-in name (paper_sim, quick, stream) or a YAML file path.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from scripts.argcheck import DEFAULT_SCENARIO


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in name or path to a scenario YAML file")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument(
        "--view-size", type=int, nargs=2, default=(640, 480), metavar=("W", "H"), help="size of view.png in pixels"
    )


def topdown_figure(world):
    """Matplotlib figure of the ground truth: surfaces, walls, elevation, start and goal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Patch as LegendPatch

    gt, scn = world.ground_truth, world.scenario
    colours = np.array([world.textures[n].reshape(-1, 3).mean(0) / 255.0 for n in gt.surface_names])
    img = colours[gt.labels]  # (nx, ny, 3)
    walls = gt.wall_raster(gt.cell_m)
    img[walls] = 0.1
    fig, ax = plt.subplots(figsize=(8, 8 * scn.size[1] / scn.size[0] + 1))
    ax.imshow(
        np.transpose(img, (1, 0, 2)), origin="lower", extent=(0, scn.size[0], 0, scn.size[1]), interpolation="nearest"
    )
    if scn.elevation:
        H = gt.height_raster(gt.cell_m)
        xs = (np.arange(H.shape[0]) + 0.5) * gt.cell_x
        ys = (np.arange(H.shape[1]) + 0.5) * gt.cell_y
        if np.ptp(H) > 1e-6:
            cs = ax.contour(xs, ys, H.T, levels=6, colors="k", linewidths=0.6, alpha=0.7)
            ax.clabel(cs, fmt="%.2f m", fontsize=6)
    for pose, colour, label in ((scn.start, "tab:green", "start"), (scn.goal, "tab:red", "goal")):
        ax.plot(pose[0], pose[1], "o", color=colour, ms=9, mec="k")
        ax.arrow(
            pose[0],
            pose[1],
            0.8 * math.cos(pose[2]),
            0.8 * math.sin(pose[2]),
            color=colour,
            width=0.05,
            length_includes_head=True,
        )
        ax.annotate(label, (pose[0], pose[1]), textcoords="offset points", xytext=(6, 6), fontsize=9)
    handles = [
        LegendPatch(
            color=colours[i],
            label=f"{n}: mu={scn.surfaces[n].friction:g}, "
            f"{'favourable' if scn.surfaces[n].favorable else 'unfavourable'}",
        )
        for i, n in enumerate(gt.surface_names)
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"{scn.name}: ground truth ({scn.size[0]:g} x {scn.size[1]:g} m)")
    return fig


def overview_view(world, width: int, height: int):
    """RGB image from 2.5 m above and 2 m behind the start, looking toward the goal."""
    import numpy as np

    from envs.go2.camera import CameraConfig, look_at, render

    scn = world.scenario
    sx, sy, _ = scn.start
    heading = math.atan2(scn.goal[1] - sy, scn.goal[0] - sx)
    d = np.array([math.cos(heading), math.sin(heading), 0.0])
    ground = world.ground_truth.height_at(sx, sy)
    eye = np.array([sx, sy, ground + 2.5]) - 2.0 * d
    target = np.array([sx, sy, ground]) + 4.0 * d
    cfg = CameraConfig(width_px=width, height_px=height, fov_deg=70.0, far_m=40.0)
    rgb, _, _ = render(world.client_id, look_at(eye, target), cfg)
    return rgb


#: flag dest -> experiment-tree key: a --config's ``scenario:`` is the world this command runs in
CONFIG_BINDINGS = {"scenario": ("scenario", None)}


def run(args: argparse.Namespace) -> int:
    from scripts.errors import load_scenario_arg

    scenario = load_scenario_arg(args.scenario)  # before the simulator is imported: one clean line

    import cv2

    from envs.world.terrain import build_world
    from scripts.io import save_figure_atomic, write_bytes_atomic, write_json_atomic

    out = Path(args.out)
    with build_world(scenario) as world:
        save_figure_atomic(topdown_figure(world), out / "topdown.png")
        rgb = overview_view(world, *args.view_size)
        ok, png = cv2.imencode(".png", rgb[:, :, ::-1])
        write_bytes_atomic(out / "view.png", png.tobytes())
        areas = world.ground_truth.area_m2()
        summary = {
            "scenario": scenario.name,
            "size": list(scenario.size),
            "surfaces": {
                n: {"friction": s.friction, "favorable": s.favorable, "area_m2": round(areas[n], 3)}
                for n, s in scenario.surfaces.items()
            },
            "build_s": round(world.build_s, 4),
        }
        write_json_atomic(out / "summary.json", summary)
    print(f"built {scenario.name} in {summary['build_s']:.2f} s; wrote {out}/topdown.png, view.png, summary.json")
    return 0
