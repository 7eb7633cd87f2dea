"""Benchmark: TinyRenderer's cost per body-camera frame against the image size, on ``paper_sim``.

The closed loop renders the body camera (:mod:`envs.go2.camera`, 288 x 288 by default) at
2 Hz, and rendering is about half of the loop's perception share (``bench closed_loop``).
This measures what one frame costs (CPU ms of this process, median over the repeats) at the
default size and at half, a quarter and twice it, from the same pose in the same world, and
the same render from a client holding nothing (the renderer's fixed cost). If the cost grows
with the pixels, rendering less geometry cannot help; only a smaller or different image can,
and that changes the method's inputs. Also reported: the share of the default image's pixels
that see terrain (finite depth).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import time

#: image sizes (square, pixels) measured, as fractions of the default camera's width
SIZE_FACTORS: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0)


def bench_view(world, config):
    """``T_odom_cam`` of the benchmarks' body-camera view of ``paper_sim``: across the ice border."""
    import numpy as np

    from envs.go2.camera import base_camera_pose

    x, y, yaw = 4.5, 9.0, 0.3
    z = float(world.ground_truth.height_at(x, y)) + 0.30
    return base_camera_pose(np.array([x, y, z]), np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]), config)


def _cpu_ms(client_id: int, T, cfg, frames: int, repeats: int) -> float:
    from envs.go2.camera import render

    render(client_id, T, cfg)  # warm-up
    per = []
    for _ in range(repeats):
        c0 = time.process_time()
        for _ in range(frames):
            render(client_id, T, cfg)
        per.append((time.process_time() - c0) * 1e3 / frames)
    return float(statistics.median(per))


def bench(args: argparse.Namespace) -> dict:
    """CPU ms per rendered frame at several image sizes (a dict for ``go2trav bench``)."""
    import numpy as np
    import pybullet as p

    from envs.go2.camera import CameraConfig, render
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world

    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    frames = 2 if quick else 5
    default = CameraConfig()
    sizes = {}
    with build_world(load_scenario("paper_sim")) as world:
        T = bench_view(world, default)  # the pose does not depend on the image size
        for factor in SIZE_FACTORS:
            px = int(round(default.width_px * factor))
            cfg = dataclasses.replace(default, width_px=px, height_px=px)
            ms = _cpu_ms(world.client_id, T, cfg, frames, repeats)
            sizes[str(px)] = {"pixels": px * px, "cpu_ms_median": round(ms, 3)}
        _, depth, _ = render(world.client_id, T, default)
        terrain_fraction = float(np.isfinite(depth).mean())
    empty = p.connect(p.DIRECT)
    try:
        empty_ms = _cpu_ms(empty, T, default, frames, repeats)
    finally:
        p.disconnect(empty)
    d = str(default.width_px)
    base_ms = sizes[d]["cpu_ms_median"]
    return {
        "scenario": "paper_sim",
        "default_px": default.width_px,
        "sizes": sizes,
        # each size's cost as a multiple of the default's, beside its pixel count's multiple
        "cost_vs_default": {k: round(v["cpu_ms_median"] / base_ms, 3) for k, v in sizes.items()},
        "pixels_vs_default": {k: round(v["pixels"] / sizes[d]["pixels"], 3) for k, v in sizes.items()},
        "empty_client_cpu_ms_median": round(empty_ms, 3),
        "terrain_pixel_fraction": round(terrain_fraction, 4),
        "frames": frames,
        "repeats": repeats,
    }
