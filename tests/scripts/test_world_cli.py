"""`go2trav world` on built-ins and on unseen scenario files; malformed files fail in one line."""

from __future__ import annotations

import json
import subprocess
import sys

import yaml

from envs.world.generator import generate_scenario
from scripts.cli import main


def test_world_writes_three_files(tmp_path):
    assert main(["world", "--scenario", "quick", "--out", str(tmp_path), "--view-size", "160", "120"]) == 0
    for f in ("topdown.png", "view.png", "summary.json"):
        assert (tmp_path / f).stat().st_size > 100
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["scenario"] == "quick" and s["size"] == [8.0, 6.0]
    assert set(s["surfaces"]) == {"floor", "ice"}
    assert abs(sum(v["area_m2"] for v in s["surfaces"].values()) - 48.0) < 1e-6
    assert s["surfaces"]["ice"] == {"friction": 0.3, "favorable": False, "area_m2": 5.6}
    assert s["build_s"] > 0


def test_world_on_unseen_file(tmp_path):
    f = tmp_path / "unseen.yaml"
    f.write_text(yaml.safe_dump(generate_scenario(11).data))
    out = tmp_path / "out"
    assert main(["world", "--scenario", str(f), "--out", str(out), "--view-size", "160", "120"]) == 0
    assert json.loads((out / "summary.json").read_text())["scenario"] == "generated_s11"


def test_malformed_file_exits_nonzero_with_one_line(tmp_path):
    d = generate_scenario(3).data
    d["surfaces"][d["default_surface"]]["friction"] = -0.2
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(d))
    proc = subprocess.run(
        [sys.executable, "-m", "scripts.cli", "world", "--scenario", str(f), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode != 0
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "friction" in lines[0] and "-0.2" in lines[0]
    assert not (tmp_path / "o" / "summary.json").exists()
