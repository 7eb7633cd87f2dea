"""Random scenario files that follow the contract (for build and CLI tests)."""

from __future__ import annotations

import numpy as np

from envs.world.scenario import TEXTURE_KINDS


def random_scenario_dict(seed: int) -> dict:
    rng = np.random.default_rng(seed)
    m = 0.4
    sx, sy = float(rng.uniform(4, 25)), float(rng.uniform(3, 15))
    n_surf = int(rng.integers(1, 6))
    names = [f"s{i}" for i in range(n_surf)]
    surfaces = {
        n: {
            "friction": float(rng.uniform(0.05, 2.0)),
            "favorable": bool(rng.integers(0, 2)),
            "texture": {"kind": str(rng.choice(TEXTURE_KINDS)), "seed": int(rng.integers(0, 100))},
        }
        for n in names
    }
    patches = []
    for _ in range(int(rng.integers(0, 6))):
        surface = str(rng.choice(names))
        if rng.random() < 0.5:
            x0, x1 = sorted(rng.uniform(0, sx, 2))
            y0, y1 = sorted(rng.uniform(0, sy, 2))
            if x1 - x0 > 1e-3 and y1 - y0 > 1e-3:
                patches.append({"surface": surface, "rect": [float(x0), float(y0), float(x1), float(y1)]})
        else:
            pts = np.column_stack([rng.uniform(0, sx, 3), rng.uniform(0, sy, 3)])
            u, v = pts[1] - pts[0], pts[2] - pts[0]
            a = u[0] * v[1] - u[1] * v[0]
            if abs(a) > 1e-3:
                patches.append({"surface": surface, "polygon": pts.round(3).tolist()})
    elevation = []
    if rng.random() < 0.6:
        x0 = float(rng.uniform(0, sx * 0.7))
        elevation.append(
            {
                "kind": "ramp",
                "rect": [x0, 0.0, min(sx, x0 + float(rng.uniform(0.5, 3))), sy],
                "rise": float(rng.uniform(-0.15, 0.15)),
                "axis": "x",
            }
        )
    if rng.random() < 0.6:
        elevation.append(
            {
                "kind": "bump",
                "center": [float(rng.uniform(0, sx)), float(rng.uniform(0, sy))],
                "radius": float(rng.uniform(0.3, 2.0)),
                "height": float(rng.uniform(0.01, 0.15)),
            }
        )
    return {
        "name": f"random_{seed}",
        "size": [sx, sy],
        "default_surface": names[0],
        "surfaces": surfaces,
        "patches": patches,
        "elevation": elevation,
        # poses at least the footprint's half diagonal (0.38 m) inside the world, as the contract asks
        "start": [float(rng.uniform(m, sx - m)), float(rng.uniform(m, sy - m)), float(rng.uniform(-3, 3))],
        "goal": [float(rng.uniform(m, sx - m)), float(rng.uniform(m, sy - m)), 0.0],
    }
