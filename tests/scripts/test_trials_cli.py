"""Trials reproduce for one seed, in a process pool, in this process and under Ray."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scripts.cli import main
from scripts.trials import run_trials, wilson_ci95
from tests.helpers import trial_metrics, trial_rows, trials_argv


def test_same_seed_same_trials_whatever_the_worker_count(tmp_path):
    args = trials_argv(trials=2, seed=3, max_time_s=40)
    # a process pool, then this process: each trial's result depends on its seed only
    assert main(args + ["--workers", "2", "--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "b")]) == 0
    a, b = trial_metrics(tmp_path / "a"), trial_metrics(tmp_path / "b")
    assert a == b and len(a) == 4
    assert a[0]["trajectory"] != a[1]["trajectory"]  # per-trial start jitter differs
    s = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert s["methods"]["oracle"]["success_rate"] == 1.0  # a 6 m goal with a detour to take
    assert s["methods"]["oracle"]["e_bad_pct"]["mean"] < s["methods"]["naive"]["e_bad_pct"]["mean"]
    rows = {(r["method"], r["trial"]): r for r in trial_rows(tmp_path / "a")}
    for m in ("oracle", "naive"):  # failed plans and recoveries by kind, per trial
        per = s["methods"][m]["planning"]
        assert [p["trial"] for p in per] == [0, 1]
        for p in per:
            r = rows[(m, p["trial"])]
            assert p["plan_failures"] == r["plan_failures"] and p["recoveries"] == r["recoveries"]
            assert p["failed_plans"] == sum(p["plan_failures"].values())
    for f in ("report.md", "paths.png"):
        assert (tmp_path / "a" / f).stat().st_size > 0


def test_ray_backend_matches_the_in_process_run(tmp_path):
    """Ray runs the same trial function (the process pool: the test above)."""
    pytest.importorskip("ray")
    common = dict(
        scenario_arg="quick", methods=["oracle"], n_trials=2, seed=5, model=None, max_time_s=30.0, progress=False
    )
    run_trials(out=tmp_path / "here", workers=1, backend="process", **common)
    run_trials(out=tmp_path / "ray", workers=2, backend="ray", **common)
    assert trial_metrics(tmp_path / "here") == trial_metrics(tmp_path / "ray")


def test_wilson_interval_and_bad_arguments(tmp_path):
    lo, hi = wilson_ci95(5, 5)
    assert 0.5 < lo < 0.6 and hi == 1.0
    assert wilson_ci95(0, 0) == (0.0, 1.0)
    assert main(["trials", "--methods", "offline", "--out", str(tmp_path)]) == 2  # no model
    assert main(["trials", "--methods", "teleport", "--out", str(tmp_path)]) == 2


def test_trials_run_on_an_unseen_scenario_file(tmp_path):
    import yaml

    from envs.world.generator import generate_scenario

    d = generate_scenario(21).data
    d["goal"] = [min(d["size"][0] - 1.0, d["start"][0] + 2.0), d["start"][1], 0.0]
    f = tmp_path / "unseen.yaml"
    f.write_text(yaml.safe_dump(d))
    out = tmp_path / "t"
    assert (
        main(
            [
                "trials",
                "--scenario",
                str(f),
                "--methods",
                "oracle,naive",
                "--trials",
                "1",
                "--max-time",
                "15",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert len(rows) == 2 and all("error" not in r for r in rows)
    assert json.loads((out / "summary.json").read_text())["scenario"] == "generated_s21"


def test_trial_statistics_use_the_student_t_interval():
    """Five trials: the t quantile with 4 degrees of freedom (2.776, not the normal 1.96); one
    trial: no std and no interval (the report prints the mean alone). The campaign's intervals
    over seeds are the same function."""
    from scipy.stats import t

    from scripts.campaign_report import over_seeds
    from scripts.trials_report import _fmt, summarise

    L = [20.1, 20.9, 21.4, 20.3, 20.6]
    rows = [{"method": "m", "trial": k, "success": True, "path_length_m": v} for k, v in enumerate(L)]
    s = summarise(rows, ["m"])["m"]["path_length_m"]
    half = t.ppf(0.975, 4) * np.std(L, ddof=1) / np.sqrt(5)
    assert s["ci95"] == pytest.approx([np.mean(L) - half, np.mean(L) + half])
    assert s["ci95"] == pytest.approx(over_seeds(L)["ci95"])
    one = summarise(rows[:1], ["m"])["m"]
    assert one["path_length_m"] == {"mean": 20.1, "std": None, "ci95": None}
    assert _fmt(one, "path_length_m") == "20.10"
    empty = over_seeds([None, float("nan")])
    assert empty["mean"] is None and empty["ci95"] is None


def test_a_crashed_retention_trial_leaves_the_campaign_summary_whole():
    """A crashed trial holds no metrics; the retention means skip it, as the chains' windows do."""
    from scripts.campaign_report import summarise

    ok = {"method": "m", "seed": 0, "trial": 1, "success": True, "e_bad_pct": 2.0, "path_length_m": 10.0, "wall_s": 1}
    crashed = {"method": "m", "seed": 0, "trial": 2, "success": False, "reason": "error", "error": "boom", "wall_s": 1}
    rows = [{**ok, "phase": "campaign"}, {**ok, "phase": "retention"}, {**crashed, "phase": "retention"}]
    out = summarise(rows, ["m"], [0], 1)["m"]
    assert out["retention"]["e_bad_pct"]["mean"] == 2.0 and out["errors"] == ["boom"]
