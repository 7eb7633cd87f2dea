"""collect survives SIGKILL with every written shard loadable; map writes its exports."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np

from scripts.cli import main
from traversability.learning.dataset import load_samples, shard_paths
from traversability.mapping.map_export import load_nav2


def test_killing_collect_leaves_every_shard_loadable(tmp_path):
    out = tmp_path / "c"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "scripts.cli",
            "collect",
            "--scenario",
            "quick",
            "--minutes",
            "5",
            "--views",
            "8",
            "--out",
            str(out),
            "--no-progress",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and len(shard_paths(out) if out.exists() else []) < 2:
            time.sleep(0.2)
        assert proc.poll() is None, "collect ended before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    shards = shard_paths(out)
    assert len(shards) >= 2
    for p in shards:  # each shard on its own
        assert len(load_samples([p.parent])) > 0
    s = load_samples(out)
    assert len(s) % 256 == 0 and len(s) >= 512  # only whole shards are on disk
    assert np.isfinite(s.X).all() and set(s.surface.tolist()) <= {"floor", "ice"}
    assert not (out / "summary.json").exists()  # the run never finished


def test_map_command_writes_exports(tmp_path, tiny_model_path):
    out = tmp_path / "m"
    assert (
        main(
            [
                "map",
                "--scenario",
                "quick",
                "--model",
                str(tiny_model_path),
                "--minutes",
                "0.15",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    s = json.loads((out / "summary.json").read_text())
    assert s["frames"] >= 15 and s["ms_per_frame"] > 0
    assert set(s["per_surface_tau"]) <= {"floor", "ice"} and "floor" in s["per_surface_tau"]
    assert set(s["delta_tau_by_weights"]) == {"sim", "real", "slip"}
    for f in ("map.npz", "tau.png", "mean_planar_slip_m.png", "report.md", "traversability.pgm"):
        assert (out / f).stat().st_size > 0
    nav = load_nav2(out / "traversability.yaml")
    assert nav.resolution_m == 0.1 and tuple(nav.origin[:2]) == (0.0, 0.0)
    # the default raw mode: map_server reads every mapped cell as a cost
    assert s["nav2"]["mode"] == "raw" and nav.mode == "raw"
    assert s["nav2"]["mapped_cells"] > 100 and s["nav2"]["read_as_cost"] >= 0.99 * s["nav2"]["mapped_cells"]
    z = np.load(out / "map.npz")
    assert z["tau"].shape == (80, 60)  # the quick world at 0.1 m
    assert (
        main(["map", "--scenario", "quick", "--model", str(tmp_path / "none.pt"), "--minutes", "1", "--out", str(out)])
        == 2
    )


def test_collect_refuses_a_folder_with_earlier_shards(tmp_path, capsys):
    from scripts.cli import main

    (tmp_path / "shard_000000.npz").write_bytes(b"an earlier run")
    assert main(["collect", "--scenario", "quick", "--minutes", "0.1", "--out", str(tmp_path)]) == 2
    assert "already holds 1 shards" in capsys.readouterr().err
    assert (tmp_path / "shard_000000.npz").read_bytes() == b"an earlier run"
