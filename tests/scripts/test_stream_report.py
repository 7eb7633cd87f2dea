"""The stream report's README tables: the promotion rate's CI over runs (stream_stats.promotion_ci),
the candidates by kind, the ablation rows and the command's errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from scripts.experiments.stream_readme import ablation_table, kind_table, main, readme_table, with_promotion_ci
from scripts.experiments.stream_report import ci_table, promotion_cell
from scripts.experiments.stream_stats import promotion_ci


def _runs(counts, method="clp"):
    return [{"method": method, "seed": 42 + i, "promoted": p, "opportunities": n} for i, (p, n) in enumerate(counts)]


def test_pooled_rate_is_total_promoted_over_total_opportunities():
    runs = _runs([(3, 10), (9, 20), (0, 30)]) + _runs([(20, 20)], method="replay")  # mean of the rates: 0.25
    rate = promotion_ci(runs, "clp", n_boot=500)
    assert rate["mean"] == pytest.approx(12 / 60) and rate["n_runs"] == 3  # Replay's run is not CL-P's
    assert promotion_ci(runs, "replay", n_boot=500)["mean"] == 1.0


def test_equal_runs_give_a_zero_width_interval_and_unequal_runs_a_wide_one():
    same = promotion_ci(_runs([(5, 20)] * 5), n_boot=300)
    assert same["lo"] == same["hi"] == same["mean"] == 0.25
    rates = [0.1, 0.2, 0.3, 0.4, 0.5]
    spread = promotion_ci(_runs([(round(100 * r), 100) for r in rates]), n_boot=2000, seed=3)
    assert spread["mean"] == pytest.approx(0.3)
    assert 0.1 <= spread["lo"] < spread["mean"] < spread["hi"] <= 0.5
    # a mean of five equal-weight runs: the percentile interval is near mean +- 1.96 sd / sqrt(5)
    half = 1.96 * np.std(rates) / np.sqrt(5)
    assert spread["hi"] - spread["lo"] == pytest.approx(2 * half, rel=0.25)


def test_same_seed_same_interval_and_no_interval_without_opportunities():
    runs = _runs([(1, 10), (4, 10), (7, 10)])
    assert promotion_ci(runs, seed=5) == promotion_ci(runs, seed=5)
    assert promotion_ci(runs, "replay") is None
    assert promotion_ci(_runs([(0, 0), (0, 0)])) is None
    with pytest.raises(ValueError, match="n_boot"):
        promotion_ci(runs, n_boot=0)


def _summary():
    ci = {"lo": -1.0, "mean": 0.0, "hi": 1.0}
    row = {"promoted": 5, "opportunities": 20}
    return {
        "seeds": [42, 43],
        "orders": [{}, {}],
        "n_anchor": 300,
        "n_stream": 900,
        "wall_s": 10.0,
        "calibration": {"optimizer": "adamw", "lr_used": 1e-4},
        "config": {"n_boot": 400},
        "all_orders": {
            "methods": {"clp": dict(row), "replay": {"promoted": 18, "opportunities": 20}},
            "ci": {
                "clp": {k: dict(ci) for k in ("adapt_pct", "lab_pct", "anchor_nll_pct")},
                "replay": {k: dict(ci) for k in ("adapt_pct", "lab_pct", "anchor_nll_pct")},
                **{k: dict(ci) for k in ("clp_minus_replay", "anchor_reduction_pct", "adapt_ratio")},
                "n_boot": 400,
                "level": 0.95,
            },
            "target": {
                "clp_promoted_fraction": 0.25,
                "anchor_reduction_pct": 50.0,
                "adapt_ratio": 0.9,
                "meets_anchor_target": True,
                "meets_adapt_target": True,
                "meets_promotion_target": True,
                "difference_ci_excludes_0": False,
            },
        },
    }


def test_an_older_run_gets_its_interval_from_runs_json(tmp_path):
    runs = _runs([(1, 10), (4, 10)]) + _runs([(9, 10), (9, 10)], method="replay")
    (tmp_path / "runs.json").write_text(json.dumps([{"runs": runs[:1] + runs[2:3]}, {"runs": runs[1:2] + runs[3:]}]))
    summary = with_promotion_ci(_summary(), tmp_path)
    assert summary["all_orders"]["ci"]["clp"]["promoted_fraction"] == promotion_ci(runs, "clp", n_boot=400)
    assert summary["all_orders"]["ci"]["replay"]["promoted_fraction"]["mean"] == 0.9
    text = "\n".join(readme_table({"stream": summary}))
    assert f"CL-P promoted 25.0 % (95 % CI over runs [{100 * promotion_ci(runs, n_boot=400)['lo']:.1f}," in text
    # a run that has them is left as it is, without reading runs.json
    (tmp_path / "runs.json").unlink()
    assert with_promotion_ci(summary, tmp_path) is summary


def test_the_ci_table_has_a_promotion_column():
    ci = _summary()["all_orders"]["ci"]
    ci["clp"]["promoted_fraction"] = {"mean": 0.234, "lo": 0.2, "hi": 0.27, "n_runs": 15}
    lines = ci_table(ci, ["clp", "replay"])
    assert "promoted % (95 % CI over runs)" in lines[0]
    assert lines[2].endswith("| 23.4 [20.0, 27.0] |") and lines[3].endswith("| n/a |")
    assert promotion_cell(None) == "n/a"


def test_kind_table_pools_refit_and_step_candidates_per_method():
    summary = _summary()
    methods = summary["all_orders"]["methods"]
    methods["clp"]["by_candidate"] = {
        "refit": {"opportunities": 7, "promoted": 2},
        "steps": {"opportunities": 13, "promoted": 3},
    }
    methods["replay"]["by_candidate"] = {
        "refit": {"opportunities": 7, "promoted": 6},
        "steps": {"opportunities": 13, "promoted": 12},
    }
    lines = kind_table({"stream": summary, "plain": _summary()})
    assert lines[0] == "| stream | CL-P refit | CL-P steps | Replay refit | Replay steps |"
    assert lines[2:] == ["| `stream` | 2 / 7 | 3 / 13 | 6 / 7 | 12 / 13 |"]  # a run without refits has no row
    assert kind_table({"plain": _summary()}) == []


def test_ablation_rows_follow_their_runs():
    a, b = _summary(), _summary()
    b["all_orders"]["methods"]["clp"]["promoted"] = 9
    b["all_orders"]["ci"]["clp"]["adapt_pct"]["mean"] = 12.345
    b["scenario"] = a["scenario"] = "stream"
    lines = ablation_table({"paper": a, "+ refits": b})
    assert lines[0].startswith("| `stream`, 2 seeds x 2 order(s) | CL-P promoted |")
    assert lines[2] == "| paper | 5 / 20 | 0.00 | 0.00 | 0.00 [-1.00, 1.00] |"
    assert lines[3] == "| + refits | 9 / 20 | 12.35 | 0.00 | 0.00 [-1.00, 1.00] |"


def test_command_prints_from_run_folders_and_refuses_bad_arguments_in_one_line(tmp_path, capsys):
    summary = _summary()
    summary["all_orders"]["ci"]["clp"]["promoted_fraction"] = {"mean": 0.25, "lo": 0.2, "hi": 0.3, "n_runs": 2}
    summary["all_orders"]["ci"]["replay"]["promoted_fraction"] = {"mean": 0.9, "lo": 0.9, "hi": 0.9, "n_runs": 2}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    assert main([f"stream={tmp_path}"]) == 0
    assert capsys.readouterr().out.splitlines() == readme_table({"stream": summary})
    for bad in ([], ["no-equals-sign"], [f"x={tmp_path / 'missing'}"]):
        assert main(bad) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and ("usage:" in captured.err or len(captured.err.splitlines()) == 1)
    assert main([f"x={tmp_path / 'missing'}"]) == 2 and "missing" in capsys.readouterr().err


def test_the_targets_sentence_follows_the_flags():
    from scripts.experiments.stream_readme import target_verdicts

    summary = _summary()
    t, ci = summary["all_orders"]["target"], summary["all_orders"]["ci"]
    text = target_verdicts(t, ci)
    assert "25-90 %: met;" in text and "excluding 0: **not met**;" in text  # the CI includes 0 here
    assert "90 % of Replay's: met;" in text and "Lab <= 10 %: met." in text
    ci["replay"]["lab_pct"]["mean"] = 10.5
    t["meets_promotion_target"] = False
    text = target_verdicts(t, ci)
    assert "25-90 %: **not met**;" in text and "Lab <= 10 %: **not met**." in text
