"""`go2trav plan`: oracle and npz costmaps, every planner's outputs, one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scripts.cli import main
from tests.planning.nav2_files import nav2_path

SUMMARY_KEYS = {"status", "cost", "length_m", "plan_ms", "expansions", "bad_fraction"}


def _read(out):
    return json.loads((out / "summary.json").read_text()), json.loads((out / "path.json").read_text())


def test_oracle_lattice_writes_path_figure_summary(tmp_path):
    out = tmp_path / "o"
    assert main(["plan", "--scenario", "quick", "--oracle", "--planner", "lattice", "--out", str(out)]) == 0
    summary, path = _read(out)
    assert set(summary) == SUMMARY_KEYS and summary["status"] == "found"
    assert 0.0 <= summary["bad_fraction"] <= 1.0 and summary["expansions"] > 0
    assert summary["length_m"] == pytest.approx(path["length_m"])
    poses = np.array(path["poses"])
    assert poses.shape[1] == 3 and np.allclose(poses[0], path["start"], atol=1e-4)
    assert (out / "plan.png").stat().st_size > 1000


def test_npz_costmap_with_nav2_file_and_sampling(tmp_path):
    tau = np.ones((60, 40))
    tau[25:30, :30] = 0.0
    tau[10:15, 30:] = np.nan
    np.savez(tmp_path / "m.npz", tau=tau, origin_xy=np.array([0.0, 0.0]), resolution_m=0.1)
    common = ["--costmap", str(tmp_path / "m.npz"), "--start", "0.8,1.0,0", "--goal", "5.2,1.0,0"]
    assert main(["plan", *common, "--primitives", str(nav2_path("ackermann")), "--out", str(tmp_path / "a")]) == 0
    s, _ = _read(tmp_path / "a")
    assert s["status"] == "found" and s["bad_fraction"] is None
    assert main(["plan", *common, "--planner", "bitstar", "--time-limit", "0.3", "--out", str(tmp_path / "b")]) == 0
    s, p = _read(tmp_path / "b")
    assert s["status"] == "found" and np.array(p["poses"])[:, 1].max() > 3.0


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--scenario", "quick", "--oracle", "--start", "0.2,3,0"], "footprint at this yaw leaves the world"),
        (["--scenario", "quick", "--oracle", "--costmap", "x.npz"], "exactly one of"),
        (["--scenario", "quick", "--oracle", "--start", "1,2"], "--start '1,2': must be x,y,yaw"),
        (["--scenario", "quick", "--oracle", "--goal", "100,1,0"], "--goal '100,1,0': the 0.7 x 0.31 m footprint"),
        (["--costmap", "missing.npz", "--start", "1,1,0", "--goal", "2,2,0"], "no such file"),
    ],
)
def test_bad_requests_fail_in_one_line(tmp_path, capsys, argv, message):
    assert main(["plan", *argv, "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_resolution_mismatch_is_a_user_error(tmp_path, capsys):
    f = nav2_path("diff")  # 0.05 m primitives on the 0.1 m oracle map
    assert main(["plan", "--scenario", "quick", "--oracle", "--primitives", str(f), "--out", str(tmp_path)]) == 2
    assert "resolution" in capsys.readouterr().err
