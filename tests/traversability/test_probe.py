"""Linear probe: do TextureBackbone descriptors tell the surfaces of ``paper_sim`` apart?

Frames are rendered from robot-like camera poses (the body camera of DESIGN.md on a base
0.30 m above the ground, so the camera is ~0.35 m high) placed 1-3 m before a surface
border with a random heading, so most frames show two or three surfaces. The ground truth
of a patch is the surface under the centroid of its footprint (the 4 patch corners
deprojected at the patch's median depth, as the association does); patches whose ground
point lies 1-4 m ahead of the camera (horizontal distance) are kept. A multinomial
logistic regression (torch, full batch L-BFGS, standardised inputs) is fitted on the
frames of one pose set (seed A) and scored on another (seed B).

The full figure for the resolution report::

    .venv/bin/python -m tests.traversability.test_probe --frames 200
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
import torch

from envs.go2.camera import CameraConfig, base_camera_pose, render
from envs.world.scenario import load_scenario
from envs.world.terrain import build_world
from traversability.perception.features import TextureBackbone
from traversability.perception.footprints import deproject_patch_corners

BASE_HEIGHT_M = 0.30  # base origin above the ground; the camera sits 0.05 m higher
NEAR_M, FAR_M = 1.0, 4.0  # kept patches: ground point this far ahead (horizontal)


def border_poses(gt, n: int, rng: np.random.Generator, margin_m: float = 1.0) -> np.ndarray:
    """``n`` base poses (x, y, yaw) 1-3 m before a random surface-border cell, facing it +- 30 deg."""
    lab = gt.labels
    border = np.zeros(lab.shape, bool)
    border[:-1] |= lab[:-1] != lab[1:]
    border[1:] |= lab[1:] != lab[:-1]
    border[:, :-1] |= lab[:, :-1] != lab[:, 1:]
    border[:, 1:] |= lab[:, 1:] != lab[:, :-1]
    ix, iy = np.nonzero(border)
    bx, by = (ix + 0.5) * gt.cell_x, (iy + 0.5) * gt.cell_y
    sx, sy = gt.scenario.size
    poses = []
    while len(poses) < n:
        k = rng.integers(len(bx))
        yaw = rng.uniform(-math.pi, math.pi)
        d = rng.uniform(1.0, 3.0)
        x = bx[k] - d * math.cos(yaw) + rng.normal(0, 0.3)
        y = by[k] - d * math.sin(yaw) + rng.normal(0, 0.3)
        if margin_m <= x <= sx - margin_m and margin_m <= y <= sy - margin_m:
            poses.append((x, y, yaw + rng.uniform(-math.pi / 6, math.pi / 6)))
    return np.array(poses)


def labelled_patches(world, backbone, poses: np.ndarray, camera: CameraConfig = CameraConfig()):
    """Descriptors (N, D), surface labels (N,) and frame numbers (N,) of every frame's kept patches."""
    gt = world.ground_truth
    xs, ys, fs = [], [], []
    for x, y, yaw in poses:
        z = float(gt.height_at(x, y)) + BASE_HEIGHT_M
        quat = np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)])
        T = base_camera_pose(np.array([x, y, z]), quat, camera)
        rgb, depth, K = render(world.client_id, T, camera)
        out = backbone(rgb)
        corners, valid = deproject_patch_corners(depth, K, T, out.patch_grid, camera.near_m, camera.far_m)
        centre = corners.mean(axis=1)
        dist = np.hypot(centre[:, 0] - T[0, 3], centre[:, 1] - T[1, 3])
        keep = valid & (dist >= NEAR_M) & (dist <= FAR_M)
        xs.append(out.flat()[keep])
        ys.append(gt.surface_index_at(centre[keep, 0], centre[keep, 1]).astype(np.int64))
        fs.append(np.full(int(keep.sum()), len(fs)))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(fs)


def fit_logistic(X: np.ndarray, y: np.ndarray, n_classes: int, weight_decay: float = 1e-3, steps: int = 100):
    """Multinomial logistic regression on standardised inputs; returns a predict function."""
    mu, sd = X.mean(axis=0), X.std(axis=0) + 1e-6
    Xt = torch.from_numpy(((X - mu) / sd).astype(np.float32))
    yt = torch.from_numpy(y)
    W = torch.zeros(X.shape[1], n_classes, requires_grad=True)
    b = torch.zeros(n_classes, requires_grad=True)
    opt = torch.optim.LBFGS([W, b], lr=1.0, max_iter=steps, history_size=20, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(Xt @ W + b, yt) + weight_decay * (W * W).sum()
        loss.backward()
        return loss

    opt.step(closure)
    W_np, b_np = W.detach().numpy(), b.detach().numpy()
    return lambda Z: np.argmax(((Z - mu) / sd) @ W_np + b_np, axis=1)


def probe(n_train: int, n_test: int, seed_train: int = 1, seed_test: int = 2) -> dict:
    """Fit on ``n_train`` frames (seed A), score on ``n_test`` frames (seed B); a summary dict."""
    torch.set_num_threads(min(2, torch.get_num_threads()))
    world = build_world(load_scenario("paper_sim"))
    try:
        gt = world.ground_truth
        backbone = TextureBackbone()
        t0 = time.perf_counter()
        Xa, ya, _ = labelled_patches(world, backbone, border_poses(gt, n_train, np.random.default_rng(seed_train)))
        Xb, yb, fb = labelled_patches(world, backbone, border_poses(gt, n_test, np.random.default_rng(seed_test)))
        t_data = time.perf_counter() - t0
        predict = fit_logistic(Xa, ya, len(gt.surface_names))
        pa, pb = predict(Xa), predict(Xb)
        names = gt.surface_names
        per_class = {n: float(np.mean(pb[yb == k] == k)) if np.any(yb == k) else None for k, n in enumerate(names)}
        return {
            "train_frames": n_train,
            "test_frames": n_test,
            "seeds": [seed_train, seed_test],
            "train_patches": int(len(ya)),
            "test_patches": int(len(yb)),
            "test_frames_with_several_surfaces": int(sum(np.unique(yb[fb == f]).size > 1 for f in np.unique(fb))),
            "test_patches_per_surface": {n: int(np.sum(yb == k)) for k, n in enumerate(names)},
            "train_accuracy": float(np.mean(pa == ya)),
            "test_accuracy": float(np.mean(pb == yb)),
            "test_accuracy_per_surface": per_class,
            "frames_and_features_s": round(t_data, 2),
        }
    finally:
        world.close()


def test_linear_probe_identifies_surfaces():
    r = probe(n_train=30, n_test=30)
    # every frame shows ground in range and the sets hold all three surfaces
    assert r["test_patches"] > 30 * 200
    assert r["test_frames_with_several_surfaces"] >= 20, r
    assert all(v > 100 for v in r["test_patches_per_surface"].values()), r
    assert r["test_accuracy"] >= 0.95, r


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200, help="frames per pose set (train and test)")
    parser.add_argument("--seeds", type=int, nargs=2, default=(1, 2))
    a = parser.parse_args()
    print(json.dumps(probe(a.frames, a.frames, *a.seeds), indent=2))
