"""Stream benchmark (Sec. IV-C, Table II, Fig. 2): phases, metrics, and the command end to end.

Fixtures ``sets`` and ``data_dir``: tests/scripts/conftest.py; the lr calibration: test_stream_calibration."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch

from scripts.cli import main
from scripts.experiments.stream_study import (
    StreamStudyConfig,
    reorder_stream,
    run_stream_study,
    split_recording,
    stream_orders,
    stream_phases,
)
from scripts.stream import load_stream_data
from tests.scripts.stream_data import SYNTHETIC_GRID, stream_on_data
from traversability.learning.dataset import SampleSet
from traversability.learning.training import TrainConfig

torch.set_num_threads(1)


def test_phases_and_orders(sets):
    s = sets["stream"]
    ph = stream_phases(s)
    assert [p.surface for p in ph] == ["grass", "textured_foam", "foam"]
    assert [(p.start, p.end) for p in ph] == [(0, 130), (130, 260), (260, 390)]
    orders = stream_orders(s, 3)
    assert len({tuple(o) for o in orders}) == 3 and orders[0] == ["grass", "textured_foam", "foam"]
    r = reorder_stream(s, orders[1])
    assert [p.surface for p in stream_phases(r)] == orders[1]
    np.testing.assert_array_equal(r.X[:130], s.X[130:260])  # phases keep their recorded order
    with pytest.raises(ValueError, match="contiguous"):
        stream_phases(SampleSet.concatenate([s[np.arange(0, 10)], s[np.arange(200, 210)], s[np.arange(10, 20)]]))
    with pytest.raises(ValueError, match="stream-orders"):
        stream_orders(s, 4)


def test_study_metrics_are_consistent(sets):
    cfg = StreamStudyConfig(seeds=(42,), init_train=TrainConfig(max_epochs=40, patience=10))
    res = run_stream_study(sets["initial"], sets["anchor"], sets["stream"], sets["tests"], cfg)
    runs = {r["method"]: r for r in res["runs"]}
    assert set(runs) == {"clp", "replay", "naive"}
    init = {m: r["smae_by_phase"][0] for m, r in runs.items()}
    assert init["clp"] == init["replay"] == init["naive"]  # one shared initial model
    for m, r in runs.items():
        smae = r["smae_by_phase"]
        assert len(smae) == 4
        for i, surf in enumerate(res["order"]):
            assert r["adapt_per_surface_pct"][surf] == pytest.approx(
                100 * (smae[i][surf] - smae[i + 1][surf]) / smae[i][surf]
            )
        assert r["adapt_pct"] == pytest.approx(np.mean(list(r["adapt_per_surface_pct"].values())))
        assert r["lab_pct"] == pytest.approx(100 * (smae[-1]["floor"] - smae[0]["floor"]) / smae[0]["floor"])
        assert r["final_macro_mae"] == pytest.approx(np.mean(list(smae[-1].values())))
        assert r["promoted"] + r["gate_rejected"] + r["recent_rejected"] + r["non_finite"] == r["opportunities"]
        assert r["opportunities"] == runs["clp"]["opportunities"] >= 3  # the same stream for everyone
        deployed = [e["J_anc_deployed"] for e in r["events"]]
        assert r["anchor_nll_final"] == pytest.approx(deployed[-1])
        assert r["max_memory"] <= 1000 and r["max_replay_drawn"] <= 150
    assert runs["replay"]["gate_rejected"] == 0 and runs["naive"]["gate_rejected"] == 0
    assert runs["naive"]["promoted"] + runs["naive"]["non_finite"] == runs["naive"]["opportunities"]
    assert runs["naive"]["max_replay_drawn"] == 0
    # CL-P never deploys a model whose anchor NLL exceeds the per-step tolerance of its predecessor
    prev = runs["clp"]["anchor_nll_initial"]
    for e in runs["clp"]["events"]:
        assert e["J_anc_deployed"] <= prev + 0.0015 * max(abs(prev), 1e-6) + 1e-12
        prev = e["J_anc_deployed"]


def test_stream_command_end_to_end(data_dir, tmp_path):
    out = tmp_path / "run"
    rc = stream_on_data(data_dir, out, "--scenario", "stream", seeds="42-43")
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seeds"] == [42, 43]
    assert set(summary["methods"]) == {"clp", "replay", "naive"}
    for row in summary["methods"].values():
        for key in (
            "adapt_pct",
            "lab_pct",
            "anchor_nll_pct",
            "final_macro_mae",
            "promoted",
            "gate_rejected",
            "recent_rejected",
        ):
            assert key in row and np.isfinite(row[key])
    report = (out / "report.md").read_text()
    assert "CL-P (paper, hardware) | 1.658" in report and "| CL-P (ours) |" in report
    assert (out / "fig2_anchor_nll.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(list((out / "events" / "order0").glob("events_*.jsonl"))) == 6
    cal = summary["calibration"]
    assert cal["grid"] == sorted(SYNTHETIC_GRID, reverse=True) and cal["overridden_by_lr_flag"] is None
    med = {float(k): v for k, v in cal["per_lr_median_change"].items()}
    first_bad = min((lr for lr, v in med.items() if v > 0.0015), default=np.inf)
    assert cal["chosen_lr"] == max(lr for lr in med if lr < first_bad) == summary["config"]["continual"]["lr"]
    assert all(v <= 0.0015 for lr, v in med.items() if lr <= cal["chosen_lr"])  # the whole range below is stable
    assert summary["methods"]["clp"]["promoted"] >= 1  # CL-P adapts at the calibrated lr
    ci = summary["all_orders"]["ci"]
    for m in ("clp", "replay", "naive"):
        for k in ("adapt_pct", "lab_pct", "anchor_nll_pct"):
            d = ci[m][k]
            assert d["lo"] <= d["mean"] <= d["hi"] and d["mean"] == pytest.approx(summary["methods"][m][k])
    assert ci["clp_minus_replay"]["mean"] == pytest.approx(
        summary["methods"]["clp"]["anchor_nll_pct"] - summary["methods"]["replay"]["anchor_nll_pct"]
    )
    assert ci["n_boot"] >= 1000
    for m in ("clp", "replay", "naive"):  # the gate's rate, with its CI over the seeds' runs
        rate, row = ci[m]["promoted_fraction"], summary["all_orders"]["methods"][m]
        assert rate["mean"] == pytest.approx(row["promoted"] / row["opportunities"]) and rate["n_runs"] == 2
        assert rate["lo"] <= rate["mean"] <= rate["hi"]
    assert set(summary["target_shift_floor_std"]) == {"grass", "textured_foam", "foam"}
    assert "95 % CI" in report
    assert (out / "candidate_delta_anchor.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    first = (out / "events" / "order0" / "events_clp_42.jsonl").read_text()
    # rerun: the recorded stream is replayed identically, so the event logs are identical
    rc = stream_on_data(data_dir, tmp_path / "again", "--methods", "clp")
    assert rc == 0
    assert (tmp_path / "again" / "events" / "order0" / "events_clp_42.jsonl").read_text() == first
    # --lr overrides the calibration, and the report says so
    assert stream_on_data(data_dir, tmp_path / "lr", "--methods", "clp", "--lr", "1e-5") == 0
    s2 = json.loads((tmp_path / "lr" / "summary.json").read_text())
    assert s2["calibration"]["overridden_by_lr_flag"] == 1e-5 and s2["config"]["continual"]["lr"] == 1e-5
    assert "`--lr 1e-05` given" in (tmp_path / "lr" / "report.md").read_text()


def test_stream_command_three_orders(data_dir, tmp_path):
    out = tmp_path / "orders"
    extra = ("--methods", "clp,replay", "--stream-orders", "3")
    assert stream_on_data(data_dir, out, *extra, config="config_sens.yaml") == 0
    summary = json.loads((out / "summary.json").read_text())
    sens = summary["sensitivity"]
    assert [(r["lr"], r["method"]) for r in sens] == [
        (lr, m) for lr in StreamStudyConfig().sensitivity_lrs for m in ("clp", "replay")
    ]
    report = (out / "report.md").read_text()
    assert "Sensitivity to the candidate lr" in report
    # the optimiser rule's table, recomputed on this run's floor data, stands beside the headline
    cal = summary["calibration"]
    assert cal["optimizer"] == summary["config"]["continual"]["optimizer"] == "adamw"
    assert {r["optimizer"] for r in cal["optimizer_table"]} == {"adamw", "sgd"}
    assert cal["optimizer_rule_choice"] in ("adamw", "sgd", None)
    assert "Candidate optimiser (sensitivity table of the optimiser rule" in report
    # the README's Table II is generated from the run, not typed in
    from scripts.experiments.stream_readme import readme_table

    table = "\n".join(readme_table({"s": summary}))
    clp = summary["all_orders"]["methods"]["clp"]
    assert f"| `s` | CL-P | {summary['all_orders']['ci']['clp']['adapt_pct']['mean']:.2f} [" in table
    assert f"| {clp['promoted']} / {clp['opportunities']} |" in table and "3 order(s)" in table
    assert len(summary["orders"]) == 3 and len({tuple(o["order"]) for o in summary["orders"]}) == 3
    assert all(
        (out / f).exists() for f in ("fig2_anchor_nll.png", "fig2_anchor_nll_order1.png", "fig2_anchor_nll_order2.png")
    )


def test_anchor_split_from_initial_when_absent(data_dir, tmp_path):
    root = tmp_path / "noanchor"
    for p in ("initial", "stream", "test"):
        shutil.copytree(data_dir / p, root / p)
    initial, anchor, stream, tests = load_stream_data(root, 0.25)
    assert len(initial) + len(anchor) == 240 and 50 <= len(anchor) <= 70
    keys = lambda s: set(zip(s.session_id.tolist(), np.round(s.stamp_s, 6).tolist()))
    assert not keys(initial) & keys(anchor)  # grouped: no stamp on both sides
    assert sorted(tests) == ["floor", "foam", "grass", "textured_foam"] and len(stream) == 390


def test_split_recording_interleaved_walk(sets):
    # a walk that wanders floor -> grass -> floor -> foam -> grass ... (runs of 30 contacts)
    rng = np.random.default_rng(0)
    pool = {n: sets["tests"][n] for n in ("floor", "grass", "foam")}
    runs, t = [], 0.0
    for k in range(24):
        name = ("floor", "grass", "floor", "foam")[k % 4]
        part = pool[name][np.arange(30 * (k // 4) % 60, 30 * (k // 4) % 60 + 30)]
        part = SampleSet(
            **{
                **{f: getattr(part, f) for f in part.__dataclass_fields__},
                "session_id": np.full(30, "walk"),
                "stamp_s": t + 0.25 * (np.arange(30) // 2),
            }
        )
        runs.append(part)
        t += 10.0
    rec = SampleSet.concatenate(runs)
    rec = rec[rng.permutation(len(rec))]  # shard order need not be time order
    initial, anchor, stream, tests = split_recording(rec, "floor", order=["foam", "grass"], block=10, seed=0)
    assert [p.surface for p in stream_phases(stream)] == ["foam", "grass"]
    assert len(initial) + len(anchor) + len(tests["floor"]) == 360
    assert len(stream) + len(tests["grass"]) + len(tests["foam"]) == 360
    assert abs(len(anchor) - 72) <= 10 and abs(len(tests["foam"]) - 45) <= 10
    for ph in stream_phases(stream):
        assert np.all(np.diff(stream.stamp_s[ph.start : ph.end]) >= 0)  # each phase in time order
    key = lambda s: set(np.round(s.stamp_s, 6).tolist())
    assert not key(initial) & key(anchor) and not key(anchor) & key(tests["floor"])
    with pytest.raises(ValueError, match="permutation"):
        split_recording(rec, "floor", order=["foam"])
    with pytest.raises(ValueError, match="initial surface"):
        split_recording(rec, "lab")


def test_stream_command_errors(tmp_path, capsys):
    # without a data source the stream is recorded in --scenario: a bad scenario fails first
    assert main(["stream", "--out", str(tmp_path / "x"), "--scenario", "no_such_world"]) == 2
    assert "neither a file nor a built-in" in capsys.readouterr().err
    (tmp_path / "d" / "initial").mkdir(parents=True)
    assert main(["stream", "--out", str(tmp_path / "x"), "--data", str(tmp_path / "d")]) == 2
    assert "missing folder(s)" in capsys.readouterr().err
    assert main(["stream", "--out", str(tmp_path / "x"), "--data", str(tmp_path / "d"), "--seeds", "a-b"]) == 2
    assert "--seeds" in capsys.readouterr().err


def test_stream_bad_inputs_write_nothing(data_dir, tmp_path, capsys):
    out = tmp_path / "never"
    base = ["stream", "--data", str(data_dir), "--out", str(out), "--seeds", "42", "--quick"]
    assert main(base + ["--stream-orders", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--stream-orders" in err[0] and "0" in err[0]
    # an anchor smaller than min_anchor
    (tmp_path / "small.yaml").write_text("min_anchor: 301\n")
    assert main(base + ["--config", str(tmp_path / "small.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "300 contacts" in err and "min_anchor 301" in err
    # no lr of the grid meets rho_max: the closest is named
    (tmp_path / "grid.yaml").write_text("continual: {lr_grid: [0.1, 0.01]}\nsensitivity_lrs: []\n")
    assert main(base + ["--config", str(tmp_path / "grid.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "lr_grid" in err and "closest lr" in err and "rho_max" in err
    # an unknown candidate optimiser
    (tmp_path / "opt.yaml").write_text("continual: {optimizer: rmsprop}\n")
    assert main(base + ["--config", str(tmp_path / "opt.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "optimizer" in err[0] and "rmsprop" in err[0]
    assert not out.exists()
