"""Benchmark: per-frame time of the backbones, on a rendered ``paper_sim`` frame.

- ``TextureBackbone`` at 288 x 288 on one core (CPU affinity, ``cv2.setNumThreads(1)``),
  beside its target of 15 ms per frame: the default (its per-pixel steps compiled,
  :mod:`traversability.perception.texture_kernels`) and, in the same run, its numpy reference
  (``compiled=False``, the same descriptors bit for bit), alternating repeat by repeat.
- ``DINOv3Backbone`` with the ViT-S/16 architecture (12 layers, 384 wide, 6 heads, patch 16,
  4 register tokens; random weights cost the same as the real ones) at 576 x 576 on 2 torch
  threads, the paper's backbone; skipped with a reason when ``transformers`` is missing.

Both times are a full backbone call (resize, normalisation, network, token reshaping): wall
time, median and minimum over the repeats (on a shared machine the minimum is the closer to
an idle one), and the CPU time spent (the texture backbone's thread; DINOv3's whole
process), which a busy machine inflates much less than the wall time.
"""

from __future__ import annotations

import os
import time

import numpy as np

TEXTURE_TARGET_MS = 15.0


def _frame() -> np.ndarray:
    """One 288 x 288 body-camera frame of paper_sim looking across the ice border."""
    from envs.go2.camera import CameraConfig, render
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world
    from scripts.bench_camera import bench_view

    with build_world(load_scenario("paper_sim")) as world:
        cfg = CameraConfig()
        rgb, _, _ = render(world.client_id, bench_view(world, cfg), cfg)
    return rgb


def _texture(rgb: np.ndarray, frames: int, repeats: int) -> tuple[dict, dict]:
    """The default (compiled) texture backbone's entry and its numpy reference's, timed in
    alternating repeats on one core."""
    import cv2

    from traversability.perception.features import TextureBackbone

    cpus = os.sched_getaffinity(0) if hasattr(os, "sched_getaffinity") else None
    old_threads = cv2.getNumThreads()
    if cpus:
        os.sched_setaffinity(0, {min(cpus)})
    cv2.setNumThreads(1)
    backbones = (TextureBackbone(), TextureBackbone(compiled=False))
    per: list[list[float]] = [[], []]
    cpu: list[list[float]] = [[], []]
    try:
        for b in backbones:
            b(rgb)  # warm-up (the compiled one's kernels load here)
        for _ in range(repeats):
            for k, b in enumerate(backbones):
                t0, c0 = time.perf_counter(), time.thread_time()
                for _ in range(frames):
                    b(rgb)
                per[k].append((time.perf_counter() - t0) * 1e3 / frames)
                cpu[k].append((time.thread_time() - c0) * 1e3 / frames)
    finally:
        cv2.setNumThreads(old_threads)
        if cpus:
            os.sched_setaffinity(0, cpus)
    entries = tuple(_texture_entry(b, bool(cpus), frames, repeats, per[k], cpu[k]) for k, b in enumerate(backbones))
    return entries[0], entries[1]


def _texture_entry(b, one_core: bool, frames: int, repeats: int, per: list[float], cpu: list[float]) -> dict:
    ms, cpu_ms = float(np.median(per)), float(np.median(cpu))
    return {
        "input": list(b.input_size),
        "grid": list(b.grid),
        "dim": b.descriptor_dim,
        "compiled": b.compiled,
        "one_core": one_core,
        "frames_per_repeat": frames,
        "repeats": repeats,
        "ms_per_frame": round(ms, 3),
        "ms_per_frame_min": round(float(np.min(per)), 3),
        "cpu_ms_per_frame": round(cpu_ms, 3),  # this thread's CPU time: less sensitive to a busy machine
        # judged on CPU time: wall time on a shared core also counts other processes' slices
        "target_ms": TEXTURE_TARGET_MS,
        "meets_target": bool(cpu_ms <= TEXTURE_TARGET_MS),
        "meets_target_wall": bool(ms <= TEXTURE_TARGET_MS),
    }


def _dinov3(rgb: np.ndarray, repeats: int, threads: int = 2) -> dict:
    try:
        import torch
        from transformers import DINOv3ViTModel

        from traversability.perception.dino import DINOv3Backbone, DINOv3Config, vits16_config
    except ImportError as exc:
        return {"skipped": f"transformers is not installed ({exc}); pip install go2-traversability[dino]"}
    old = torch.get_num_threads()
    torch.manual_seed(0)
    model = DINOv3ViTModel(vits16_config())
    b = DINOv3Backbone(DINOv3Config(input_size=(576, 576), num_threads=threads), model=model)
    try:
        b(rgb)  # warm-up
        per, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            b(rgb)
            per.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
    finally:
        torch.set_num_threads(old)
    return {
        "architecture": "DINOv3 ViT-S/16 (random weights)",
        "input": [576, 576],
        "grid": list(b.grid),
        "dim": b.descriptor_dim,
        "parameters_m": round(sum(p.numel() for p in model.parameters()) / 1e6, 2),
        "torch_threads": threads,
        "repeats": repeats,
        "s_per_frame": round(float(np.median(per)), 3),
        "s_per_frame_min": round(float(np.min(per)), 3),
        # CPU time of the process over the call, both threads together: on an idle machine
        # the wall time is between this / threads and this
        "cpu_s_per_frame": round(float(np.median(cpu)), 3),
    }


def bench(args) -> dict:
    """Texture backbone ms per frame (1 core; compiled and reference) beside DINOv3 ViT-S/16 s per frame (2 threads)."""
    quick = bool(getattr(args, "quick", False))
    repeats = max(1, int(getattr(args, "repeats", 5)))
    rgb = _frame()
    compiled, reference = _texture(rgb, frames=5 if quick else 20, repeats=repeats)
    return {
        "texture_288": compiled,
        "texture_288_reference": reference,
        "dinov3_vits16_576": _dinov3(rgb, repeats=2 if quick else min(repeats, 5)),
    }
