"""``go2trav walk``: the summary, the contact source, bad input, and the slip it measures.

(Moved from ``tests/envs/``: library tests do not import ``scripts``.)
"""

from __future__ import annotations

import json
import math

import pytest

from scripts.cli import main


@pytest.mark.parametrize(
    "flag, source", [([], "foot_force_sensor"), (["--no-foot-sensor"], "torque (fallback: no foot-force sensor)")]
)
def test_walk_says_where_its_contacts_came_from(tmp_path, flag, source):
    out = tmp_path / "walk"
    assert (
        main(
            [
                "walk",
                "--friction",
                "1.1",
                "--duration",
                "1.5",
                "--settle",
                "0.5",
                "--cmd",
                "0.4,0,0",
                "--out",
                str(out),
                *flag,
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    det = summary["contact_detection"]
    assert det["source"] == source
    assert (det["sensor_samples"] > 0) == (not flag) and (det["fallback_samples"] > 0) == bool(flag)
    surf = summary["per_surface"]["flat_mu1.1"]
    assert surf["touchdowns"] >= 4 and set(surf["traction_index"]) == {
        "tracker",
        "realised_force",
        "qp_command",
        "pybullet_truth",
    }


def test_walk_cli_writes_summary(tmp_path):
    out = tmp_path / "walk"
    assert (
        main(["walk", "--friction", "0.6", "--duration", "2", "--settle", "0.5", "--cmd", "0.4,0,0", "--out", str(out)])
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    for key in ("sim_s", "wall_s", "rtf", "falls", "tracking", "per_surface"):
        assert key in summary
    assert set(summary["tracking"]) == {"vx_mae", "vy_mae", "wz_mae"}
    surf = summary["per_surface"]["flat_mu0.6"]
    assert surf["touchdowns"] > 10 and surf["planar_slip_m"]["median"] > 0
    assert summary["falls"] == 0 and (out / "velocity.png").stat().st_size > 1000


def test_walk_cli_refuses_bad_input(tmp_path):
    assert main(["walk", "--friction", "1", "--duration", "1", "--cmd", "0.4,0", "--out", str(tmp_path)]) == 2
    assert main(["walk", "--friction", "-1", "--duration", "1", "--cmd", "0,0,0", "--out", str(tmp_path)]) == 2


@pytest.mark.slow
def test_slip_grows_on_low_friction(tmp_path):
    med = {}
    for mu in (1.1, 0.45, 0.3):
        out = tmp_path / f"mu{mu}"
        assert main(["walk", "--friction", str(mu), "--duration", "20", "--cmd", "0.5,0,0", "--out", str(out)]) == 0
        surf = json.loads((out / "summary.json").read_text())["per_surface"][f"flat_mu{mu:g}"]
        med[mu] = (
            surf["planar_slip_m"]["median"],  # the one stance definition: the tracker, from the foot sensor
            surf["ground_truth"]["touchdown_lag_s"]["median"],  # tracker touchdown - first physical contact
        )
    assert med[0.45][0] > 1.5 * med[1.1][0]
    assert med[0.3][0] >= 2.0 * med[1.1][0]  # the friction quick and stream use doubles it
    # touchdown at the first physical contact (within one 4 ms control tick), so the slide is counted
    assert all(abs(m[1]) <= 0.004 for m in med.values()), med
    assert math.isfinite(med[0.45][0])


def test_walk_cli_on_a_scenario_names_its_surfaces(tmp_path):
    out = tmp_path / "quick"
    assert (
        main(
            [
                "walk",
                "--scenario",
                "quick",
                "--duration",
                "3",
                "--settle",
                "0.5",
                "--start",
                "2.4,3.0,0",
                "--cmd",
                "0.5,0,0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["world"] == {"scenario": "quick"} and summary["falls"] == 0
    # starts on the floor and walks onto the ice patch (x >= 3)
    assert {"floor", "ice"} <= set(summary["per_surface"])


def test_walk_drives_the_controller_the_tree_names(tmp_path, monkeypatch):
    """``--controller compiled`` and ``controller: {backend: compiled}`` in ``--config`` both walk
    with the compiled controller, and the run's config.yaml says so; the tree's ``contacts`` (here
    the compiled GRF estimate) reaches the walk's tracker and its realised-force option; the walk's
    figures are the reference's to rounding (flat ground, 1.5 s)."""
    import yaml

    from envs.go2 import compiled_controller
    from traversability.contacts import tracker

    built, trackers = [], []
    init, tracker_init = compiled_controller.CompiledTrotController.__init__, tracker.ContactTracker.__init__

    def spy(self, *args, **kwargs):
        built.append(self)
        init(self, *args, **kwargs)

    def tracker_spy(self, *args, **kwargs):
        tracker_init(self, *args, **kwargs)
        trackers.append(self)

    monkeypatch.setattr(compiled_controller.CompiledTrotController, "__init__", spy)
    monkeypatch.setattr(tracker.ContactTracker, "__init__", tracker_spy)
    argv = ["walk", "--friction", "1.1", "--duration", "1.5", "--settle", "0.5", "--cmd", "0.4,0,0"]
    assert main(argv + ["--out", str(tmp_path / "ref")]) == 0 and not built
    assert trackers[-1].config.grf.backend == "reference"
    ref = json.loads((tmp_path / "ref" / "summary.json").read_text())
    (tmp_path / "c.yaml").write_text("controller: {backend: compiled}\ncontacts: {grf: {backend: compiled}}\n")
    for how, extra in (("flag", ["--controller", "compiled"]), ("config", ["--config", str(tmp_path / "c.yaml")])):
        out = tmp_path / how
        assert main(argv + extra + ["--out", str(out)]) == 0
        assert len(built) == (1 if how == "flag" else 2)
        config = yaml.safe_load((out / "config.yaml").read_text())
        assert config["controller"]["backend"] == "compiled"
        grf_backend = "compiled" if how == "config" else "reference"
        assert config["contacts"]["grf"]["backend"] == grf_backend
        assert trackers[-1].config.grf.backend == grf_backend
        assert trackers[-1].realised_grf.config.backend == grf_backend
        fast = json.loads((out / "summary.json").read_text())
        for key in ("vx_mae", "vy_mae", "wz_mae"):
            assert fast["tracking"][key] == pytest.approx(ref["tracking"][key], abs=1e-6)
