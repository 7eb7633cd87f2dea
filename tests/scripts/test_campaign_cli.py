"""`go2trav campaign`: a tiny campaign through the CLI on an unseen, quick-sized novel world;
kill -9 during trial 2 then --resume; the learned methods never read ground-truth surfaces."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from scripts.cli import main
from tests.helpers import TRIAL_METRIC_KEYS
from tests.scripts.test_learned_trials import tiny_run  # noqa: F401 (the module-scoped tiny model fixture)

ROOT = Path(__file__).resolve().parents[2]

#: novel_sim in quick's size: a benign-looking slippery tile band across the direct route and a
#: favourable ice look-alike on the lower detour (written to tmp: a scenario file no run has seen)
NOVEL_QUICK = """\
name: novel_quick
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor:       {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  glaze_tiles: {friction: 0.3, favorable: false, texture: {kind: tiles, seed: 11, color: [204, 190, 170]}}
  frost:       {friction: 1.1, favorable: true,  texture: {kind: noise, seed: 12}}
patches:
  - {surface: glaze_tiles, rect: [3.0, 1.5, 4.5, 6.0]}
  - {surface: frost,       rect: [2.5, 0.0, 5.0, 1.5]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
"""
#: the learner tries an update within a few seconds of walking
FAST_CL = "continual:\n  min_recent_train: 4\n  min_recent_val: 1\n  max_steps: 2\n"


@pytest.fixture
def world(tmp_path):
    (tmp_path / "novel_quick.yaml").write_text(NOVEL_QUICK)
    (tmp_path / "exp.yaml").write_text(FAST_CL)
    return tmp_path


def _argv(world, model, out, *extra):
    return [
        "campaign",
        "--config",
        str(world / "exp.yaml"),
        "--scenario",
        str(world / "novel_quick.yaml"),
        "--model",
        str(model),
        "--trials",
        "2",
        "--seeds",
        "0",
        "--max-time",
        "4",
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]


def _rows(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]


def test_a_tiny_campaign_on_an_unseen_world_writes_every_output(world, tiny_run):  # noqa: F811
    out = world / "camp"
    rc = main(
        _argv(world, tiny_run, out, "--methods", "offline,clp")
        + ["--retention-scenario", "quick", "--retention-trials", "1"]
    )
    assert rc == 0
    for f in ("summary.json", "report.md", "campaign.png", "paths.png", "trials.jsonl", "campaign.json", "config.yaml"):
        assert (out / f).stat().st_size > 0, f
    s = json.loads((out / "summary.json").read_text())
    assert s["scenario"] == "novel_quick" and s["retention_scenario"] == "quick"
    assert list(s["methods"]) == ["offline", "clp"]
    for m, ms in s["methods"].items():
        assert [r["trial"] for r in ms["per_trial"]] == [1, 2]
        assert set(ms["per_trial"][0]) == {
            "trial",
            "seed",
            "success",
            "e_bad_pct",
            "path_length_m",
            "time_s",
            "promoted",
            "gate_rejected",
        }
        for k in ("early_e_bad_pct", "late_e_bad_pct", "early_path_length_m", "late_path_length_m"):
            assert ms[k]["mean"] is not None and ms[k]["ci95"] is None  # one seed: no interval
        assert set(ms["retention"]) >= {"success_rate", "e_bad_pct", "path_length_m"} and ms["retention"]["trials"] == 1
        assert not ms["errors"], ms["errors"]
    rows = _rows(out)
    assert len(rows) == 2 * 3 and {r["phase"] for r in rows} == {"campaign", "retention"}
    clp = [r for r in rows if r["method"] == "clp" and r["phase"] == "campaign"]
    # the learner is carried: trial 2's counters continue trial 1's
    assert clp[1]["continual"]["observed"] > clp[0]["continual"]["observed"] > 0
    # every candidate judged in a trial is kept with its gate objectives, and summarised per method
    for r in clp:
        assert len(r["candidates"]) == r["promoted"] + r["gate_rejected"]
    cands = s["methods"]["clp"]["candidates"]
    n = sum(len(r["candidates"]) for r in clp)
    assert (cands is None) if n == 0 else (cands["n"] == n and sum(cands["reasons"].values()) == n)
    assert s["methods"]["offline"]["candidates"] is None and "candidates" not in rows[0]
    assert (out / "state" / "clp_seed0" / "trial_2" / "learner.npz").is_file()
    assert not (out / "state" / "offline_seed0" / "trial_1" / "learner.npz").exists()
    assert "Navigation after adaptation" in (out / "report.md").read_text()
    # rerunning into the same folder without --resume is refused; with --resume nothing is left to run
    assert main(_argv(world, tiny_run, out, "--methods", "offline,clp")) == 2
    again = main(
        _argv(world, tiny_run, out, "--methods", "offline,clp", "--resume")
        + ["--retention-scenario", "quick", "--retention-trials", "1"]
    )
    assert again == 0 and len(_rows(out)) == 6


def _metrics(out: Path) -> list[dict]:
    keys = TRIAL_METRIC_KEYS + ("promoted", "gate_rejected", "continual")
    return [{k: r.get(k) for k in keys} | {"t": r["trial"]} for r in sorted(_rows(out), key=lambda r: r["trial"])]


@pytest.mark.slow
def test_kill_during_trial_2_then_resume_gives_the_uninterrupted_metrics(world, tiny_run):  # noqa: F811
    argv = _argv(world, tiny_run, world / "whole", "--methods", "clp")
    assert main(argv) == 0
    out = world / "killed"
    cmd = [sys.executable, "-m", "scripts.cli", *_argv(world, tiny_run, out, "--methods", "clp")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    first = out / "state" / "clp_seed0" / "trial_1" / "result.json"
    deadline = time.monotonic() + 300
    while not first.is_file() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # into trial 2
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert first.is_file() and not (out / "state" / "clp_seed0" / "trial_2").exists(), "not killed during trial 2"
    assert not (out / "summary.json").exists()
    assert main(_argv(world, tiny_run, out, "--methods", "clp", "--resume")) == 0
    assert _metrics(out) == _metrics(world / "whole")
    probe = np.random.default_rng(0).normal(size=(20, 384)).astype(np.float32)
    from traversability.learning.regressor import TraversabilityModel

    final = [
        TraversabilityModel.load(d / "state" / "clp_seed0" / "trial_2" / "deployed.pt") for d in (out, world / "whole")
    ]
    np.testing.assert_array_equal(final[0].predict(probe).mean, final[1].predict(probe).mean)


# ---- ground truth feeds only the metrics and the oracle ------------------------------------------

SURFACE_QUERIES = ("surface_index_at", "surface_at", "friction_at", "favorable_at", "label_raster", "favorable_raster")


def _spy_ground_truth(monkeypatch, invert: bool = False) -> list[tuple[str, str, str]]:
    """Record (query, caller file, caller function) of every surface query made outside the
    ground-truth module; with ``invert`` the favourability queries also answer the opposite."""
    from envs.world import groundtruth

    calls: list[tuple[str, str, str]] = []
    for name in SURFACE_QUERIES:
        original = getattr(groundtruth.GroundTruth, name)

        def spy(self, *a, _original=original, _name=name, **k):
            f = sys._getframe(1)
            while f is not None and (f.f_code.co_filename == groundtruth.__file__ or f.f_code.co_name == "spy"):
                f = f.f_back
            rel = Path(f.f_code.co_filename).resolve().relative_to(ROOT).as_posix() if f else "?"
            calls.append((_name, rel, f.f_code.co_name if f else "?"))
            value = _original(self, *a, **k)
            return np.logical_not(value) if invert and _name.startswith("favorable") else value

        monkeypatch.setattr(groundtruth.GroundTruth, name, spy)
    return calls


def _trial(world, model, method: str):
    from scripts.campaign import ChainTask, run_chain_trial
    from scripts.closed_loop import LEARNED, TrialSpec
    from scripts.config import build_experiment

    exp = build_experiment(
        {
            "scenario": str(world / "novel_quick.yaml"),
            "continual": {"min_recent_train": 4, "min_recent_val": 1, "max_steps": 2},
            "trials": {"max_time_s": 5.0},
        }
    )
    spec = TrialSpec(method, 1, str(model) if method in LEARNED else None, exp)
    chain_dir = tempfile.mkdtemp(prefix=f"{method}_", dir=world)
    return run_chain_trial(ChainTask(method, 0, 1, "campaign", spec, chain_dir, exp.continual))


#: where a learned method's trial may query surfaces: the simulator (envs/) and the metrics of the drive loop
METRICS = {("scripts/rollout.py", "drive"), ("scripts/rollout.py", "on_outcome")}


def test_the_learned_methods_never_read_ground_truth_surfaces(world, tiny_run, monkeypatch):  # noqa: F811
    calls = _spy_ground_truth(monkeypatch)
    r = _trial(world, tiny_run, "clp")
    assert "error" not in r, r.get("error")
    assert r["continual"]["observed"] > 0 and calls  # the learner learned; the metrics did query
    readers = {(f, fn) for _q, f, fn in calls if not f.startswith("envs/")}
    assert readers <= METRICS, readers - METRICS
    # the spy sees a real reader: the oracle's costmap comes from the ground truth
    calls.clear()
    _trial(world, tiny_run, "oracle")
    assert ("favorable_raster", "scripts/closed_loop.py", "_run") in calls


@pytest.mark.slow
def test_a_learned_trial_is_blind_to_inverted_favourability(world, tiny_run, monkeypatch):  # noqa: F811
    """Turning every favourable answer of the ground truth around changes only E_bad for clp (the
    metric), never where it walks or what it learns; the oracle, which reads it, walks elsewhere."""
    honest = {m: _trial(world, tiny_run, m) for m in ("clp", "oracle")}
    _spy_ground_truth(monkeypatch, invert=True)
    lying = {m: _trial(world, tiny_run, m) for m in ("clp", "oracle")}
    assert lying["clp"]["trajectory"] == honest["clp"]["trajectory"]
    assert lying["clp"]["continual"] == honest["clp"]["continual"]
    assert lying["clp"]["e_bad_pct"] != honest["clp"]["e_bad_pct"]
    assert lying["oracle"]["trajectory"] != honest["oracle"]["trajectory"]


def test_candidate_summary_gives_the_gate_s_relative_changes():
    from scripts.campaign_report import candidate_summary

    def cand(reason, anc, rec):
        return {
            "reason": reason,
            "J_anc_cur": 2.0,
            "J_anc_cand": 2.0 * (1 + anc),
            "J_rec_cur": -1.0,
            "J_rec_cand": -1.0 + rec,
        }

    rows = [
        {"candidates": [cand("promoted", 0.001, -0.5), cand("anchor_degraded", 0.02, -0.2)]},
        {"candidates": [cand("anchor_degraded", 0.04, -0.1)]},
        {},  # a trial without candidates
    ]
    s = candidate_summary(rows)
    assert s["n"] == 3 and s["reasons"] == {"promoted": 1, "anchor_degraded": 2}
    assert s["anchor_change_pct"]["median"] == pytest.approx(2.0)
    assert s["rejected_anchor_change_pct"]["median"] == pytest.approx(3.0)
    # J_rec(cur) is negative: the relative change divides by |J|, so a fall is negative
    assert s["recent_change_pct"]["median"] == pytest.approx(-20.0)
    assert s["anchor_change_by_indicator_pct"] is None  # no split recorded
    split = cand("anchor_degraded", 0.05, -0.1) | {
        "J_anc_by_indicator_cur": [0.4, 0.4, 0.4, 0.4, 0.4],
        "J_anc_by_indicator_cand": [0.4, 0.4, 0.4, 0.5, 0.4],
    }
    by = candidate_summary([{"candidates": [split]}])["anchor_change_by_indicator_pct"]
    assert by["cost_of_transport"] == pytest.approx(5.0) and by["planar_slip_m"] == pytest.approx(0.0)
    assert candidate_summary([{}, {"candidates": []}]) is None
    assert "by_candidate" not in s  # step candidates only: no split by kind
    kinds = candidate_summary(
        [
            {
                "candidates": [
                    cand("promoted", -0.001, -0.5) | {"candidate": "refit"},
                    cand("anchor_degraded", 0.02, -0.2) | {"candidate": "steps"},
                ]
            }
        ]
    )
    assert kinds["by_candidate"]["refit"]["reasons"] == {"promoted": 1}
    assert kinds["by_candidate"]["steps"]["anchor_change_pct"]["median"] == pytest.approx(2.0)


def test_refit_candidates_and_multi_view_samples_reach_a_campaign(world, tiny_run):  # noqa: F811
    """continual.refit_every and trials.association_views from --config reach the carried learner."""
    observed = {}
    for views in (1, 3):
        (world / f"exp{views}.yaml").write_text(FAST_CL + f"  refit_every: 1\ntrials:\n  association_views: {views}\n")
        out = world / f"camp_views{views}"
        argv = _argv(world, tiny_run, out, "--methods", "clp", "--trials", "1", "--max-time", "10")
        argv[argv.index("--config") + 1] = str(world / f"exp{views}.yaml")
        assert main(argv) == 0
        (row,) = _rows(out)
        observed[views] = row["continual"]["observed"]
        cands = row["candidates"]
        assert cands and all(c["candidate"] == "refit" for c in cands)  # every opportunity refits
    # the same walk pairs each contact with up to 3 views of its cell: more samples reach the learner
    assert observed[3] > observed[1] > 0


def test_resume_with_overwrite_is_refused_before_anything_moves(tmp_path, capsys):
    """Both flags: one line, exit 2, and the campaign folder stays where it is (it was moved
    aside first, then refused)."""
    out = tmp_path / "camp"
    out.mkdir()
    (out / "campaign.json").write_text("{}")
    argv = ["campaign", "--scenario", "quick", "--methods", "oracle", "--trials", "1", "--seeds", "0"]
    assert main([*argv, "--resume", "--overwrite", "--out", str(out)]) == 2
    err = capsys.readouterr()
    assert "--resume" in err.err and len(err.err.strip().splitlines()) == 1 and "moved" not in err.out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camp"] and (out / "campaign.json").is_file()


def test_resume_refuses_a_model_replaced_at_the_same_path(tmp_path):
    """The campaign's identity holds the model's and scenarios' contents: a retrained model.pt at
    the old path is another campaign (it was accepted, mixing trials of two models)."""
    from scripts.campaign import IDENTITY, _check_resume, identity
    from scripts.config import ExperimentConfig, override
    from scripts.errors import UserError

    model = tmp_path / "model.pt"
    model.write_bytes(b"first model")
    exp = override(ExperimentConfig(), {"trials.model": str(model)})
    out = tmp_path / "camp"
    out.mkdir()
    (out / IDENTITY).write_text(json.dumps(identity(exp)))
    _check_resume(out, identity(exp))  # the same files: resumes
    model.write_bytes(b"a retrained model")
    with pytest.raises(UserError, match="inputs_sha256.trials.model"):
        _check_resume(out, identity(exp))
    old = {k: v for k, v in identity(exp).items() if k != "inputs_sha256"}  # a campaign begun before
    (out / IDENTITY).write_text(json.dumps(old))
    _check_resume(out, identity(exp))
