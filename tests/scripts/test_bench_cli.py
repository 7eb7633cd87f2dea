"""`go2trav bench closed_loop` runs one learned closed-loop trial beside bare stepping (issue 22)."""

import json
import platform

from scripts.cli import main


def test_bench_closed_loop_quick_measures_the_loop_beside_its_ceiling(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "closed_loop", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())["components"]["closed_loop"]
    (loop,) = r["loops"]
    assert loop["sim_s"] > 5.0 and loop["replans"] >= 1
    assert r["closed_loop_rtf_median"] > 0 and r["bare_step_rtf_median"] > r["closed_loop_rtf_median"]
    assert 0 < r["closed_loop_vs_bare"] < 1
    # measured shares of the drive loop: rendering + frame pipeline, and every planning request
    assert 0 < loop["perception_share"] < 1 and 0 < loop["replanning_share"] < 1
    # and the physics steps; the three are parts of one loop
    assert 0 < loop["physics_share"] < 1
    assert loop["perception_share"] + loop["replanning_share"] + loop["physics_share"] < 1
    # perception split into the simulated camera and the pipeline's own frame updates
    assert loop["render_share"] > 0 and loop["frame_pipeline_share"] > 0
    assert abs(loop["render_share"] + loop["frame_pipeline_share"] - loop["perception_share"]) < 1e-12
    assert r["render_share_median"] == round(loop["render_share"], 4)


def test_bench_locomotion_quick_measures_the_walks_own_physics_beside_bare_stepping(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "locomotion", "--quick", "--out", str(out)]) == 0
    flat = json.loads(out.read_text())["components"]["locomotion"]["flat"]
    assert flat["falls"] == 0
    # physics is part of walking: its own rate is higher, its share of the walk below 1
    assert flat["walk_physics_rtf_median"] > flat["walk_rtf_median"] > 0
    assert 0 < flat["walk_vs_own_physics"] < 1
    # bare stepping from the walk's state: nothing drives the joints and the robot lies down
    # (a trot has at most 4 foot contacts; the folded robot touches with body and legs too)
    assert flat["contacts_end_walk"] <= 4 < flat["contacts_end_bare"]


def test_bench_contacts_quick_times_the_tracker_beside_the_session_tick(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "contacts", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())["components"]["contacts"]
    assert r["ticks"] == 500 and r["session_tick_cpu_us_median"] > 0
    for case in ("sensor", "torque", "sensor_realised"):
        assert r[f"tracker_{case}_cpu_us_median"] > 0 and r[f"tracker_{case}_vs_tick"] > 0
        assert r[f"tracker_{case}_outcomes"] > 0  # the walk closed contacts
    # the realised-force option changes the forces, not the sensor's stances
    assert r["tracker_sensor_realised_outcomes"] == r["tracker_sensor_outcomes"]


def test_bench_walk_quick_reports_the_walk_commands_own_rtf(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "walk", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())["components"]["walk"]
    (run,) = r["runs"]
    assert run["sim_s"] == 10.0 and run["falls"] == 0  # 2 s settle + 8 s on the quick world
    assert r["walk_command_rtf_median"] == run["rtf"] > 0
    assert "--duration 8" in r["command"]
    assert not (tmp_path / "bench.md").exists()  # a single component writes no target table


def test_bench_camera_quick_times_a_frame_at_each_size_and_from_an_empty_client(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "camera", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())["components"]["camera"]
    assert list(r["sizes"]) == ["72", "144", "288", "576"] and r["default_px"] == 288
    assert r["cost_vs_default"]["288"] == 1.0 and r["pixels_vs_default"]["576"] == 4.0
    assert all(s["cpu_ms_median"] > 0 for s in r["sizes"].values()) and r["empty_client_cpu_ms_median"] > 0
    # 64 times the pixels: far more than the timing noise of a shared machine
    assert r["sizes"]["576"]["cpu_ms_median"] > r["sizes"]["72"]["cpu_ms_median"]
    assert 0 < r["terrain_pixel_fraction"] < 1  # the view holds terrain and sky


def test_bench_backbones_times_the_texture_backbone_compiled_and_its_reference():
    """`bench backbones`' texture part (its DINOv3 part needs the dino extra and takes seconds)."""
    import numpy as np

    from scripts.bench_backbones import _texture

    rgb = (np.random.default_rng(0).random((288, 288, 3)) * 255).astype(np.uint8)
    fast, ref = _texture(rgb, frames=2, repeats=2)
    assert fast["compiled"] is True and ref["compiled"] is False
    for entry in (fast, ref):
        assert entry["repeats"] == 2 and entry["cpu_ms_per_frame"] > 0 and entry["dim"] == 384


def test_every_component_records_what_else_the_machine_did(tmp_path):
    """``machine_load``: steal and other processes' CPU time, per component and for the run."""
    out = tmp_path / "bench.json"
    assert main(["bench", "planning", "--quick", "--out", str(out)]) == 0
    r = json.loads(out.read_text())
    for load in (r["components"]["planning"]["machine_load"], r["machine"]["load"]):
        assert load["wall_s"] > 0 and load["cpu_count"] >= 1
        assert load["other_cpu_s"] >= 0 and load["other_cores_busy"] >= 0
        assert load["steal_s"] is None or load["steal_s"] >= 0
    assert r["machine"]["load"]["wall_s"] >= r["components"]["planning"]["machine_load"]["wall_s"]
    # the machine once: its float path holds the CPU, OS and versions (no second copy beside it)
    assert set(r["machine"]) == {"load", "float_path"}
    assert r["machine"]["float_path"]["libraries"]["python"] == platform.python_version()
    assert r["machine"]["float_path"]["os"] == platform.platform()


def test_an_earlier_result_is_refused_or_moved_aside_never_replaced(tmp_path, capsys):
    """bench's --out is a file: an existing one is refused in one line (it was silently replaced),
    and --overwrite moves it to OUT.prev-<date>-<time>.json before anything is written."""
    import argparse

    from scripts.argcheck import prepare_out
    from scripts.cli import main

    out = tmp_path / "bench.json"
    out.write_text('{"earlier": "result"}')
    assert main(["bench", "planning", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "--overwrite" in err[0]
    assert out.read_text() == '{"earlier": "result"}'
    moved = prepare_out("bench", argparse.Namespace(out=str(out), overwrite=True))
    assert moved is not None and moved.read_text() == '{"earlier": "result"}' and not out.exists()
    assert moved.name.startswith("bench.prev-") and moved.suffix == ".json"
