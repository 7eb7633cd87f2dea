"""The README's generated-worlds benchmark section (scripts.experiments.benchmark_readme): issue 21's
targets, the fusion rule of FUSION-VARIANCE, and the README printed from its committed runs."""

from __future__ import annotations

import json
from pathlib import Path

from scripts.experiments.benchmark_readme import fusion_choice, issue21_targets, main, section
from tests.helpers import figures_only

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "docs" / "results" / "benchmark"


def _summary(within: int, tau: float | None, failed: list[int], successes: int = 10) -> dict:
    per_world = [{"world": w, "methods": {"offline": {"failed_plans": [n]}}} for w, n in enumerate(failed)]
    median = sorted(failed)[len(failed) // 2] if failed else None
    return {
        "aggregate": {
            "delta_tau": {"median": tau},
            "offline_within_pp": 3.0,
            "offline_within_worlds": within,
            "offline_within_of": len(failed),
            "methods": {
                "offline": {
                    "successes": successes,
                    "trials": len(failed),
                    "failed_plans_per_trial": {"median": median, "max": max(failed, default=None)},
                }
            },
        },
        "per_world": per_world,
    }


def test_the_rule_orders_by_worlds_then_delta_tau_then_failed_plans_then_the_paper():
    ten = [0] * 10
    assert fusion_choice({"variance": _summary(8, 0.40, ten), "ema": _summary(7, 0.60, ten)}) == "variance"
    assert fusion_choice({"variance": _summary(7, 0.40, ten), "ema": _summary(8, 0.30, ten)}) == "ema"
    assert fusion_choice({"variance": _summary(8, 0.47, ten), "ema": _summary(8, 0.46, ten)}) == "variance"
    assert fusion_choice({"variance": _summary(8, 0.46, [3] + [0] * 9), "ema": _summary(8, 0.46, ten)}) == "ema"
    assert fusion_choice({"ema": _summary(8, 0.46, [3] + [0] * 9), "variance": _summary(8, 0.46, ten)}) == "variance"
    assert fusion_choice({"variance": _summary(8, 0.46, ten), "ema": _summary(8, 0.46, ten)}) == "ema"  # full tie


def test_issue21_targets_at_and_beside_each_threshold():
    met = [ok for _, ok in issue21_targets(_summary(8, 0.45, [5] * 10))]
    assert met == [True, True, True, True]
    met = [ok for _, ok in issue21_targets(_summary(7, 0.449, [6] * 10, successes=9))]
    assert met == [False, False, False, False]
    text = issue21_targets(_summary(8, 0.5, [0] * 9 + [17]))[3][0]
    assert "max 17, world 9" in text


def test_bad_arguments_get_one_line_and_exit_2(tmp_path, capsys):
    (tmp_path / "summary.json").write_text("{}")
    for args in ([], ["variance"], [f"variance={tmp_path / 'none'}"], [f"variance={tmp_path}"]):
        assert main(args) == 2, args
        out, err = capsys.readouterr()
        assert out == "" and err.startswith("benchmark_readme: error:") and err.count("\n") == 1, (args, err)


def test_the_readme_benchmark_section_is_printed_from_its_committed_runs():
    readme = (ROOT / "README.md").read_text()
    summaries = {label: json.loads((RUNS / label / "summary.json").read_text()) for label in ("variance", "ema")}
    assert section(summaries) in readme


def test_the_ema_config_is_the_default_tree_but_for_the_papers_fusion():
    """configs/map_ema.yaml (the README's `ema` run) changes map.temporal and nothing else."""
    from dataclasses import asdict, replace

    from scripts import config as xc

    exp = xc.build_experiment(xc.load_yaml(ROOT / "configs" / "map_ema.yaml"))
    default = xc.build_experiment({})
    assert exp.map.temporal == "ema" != default.map.temporal
    assert asdict(exp) == asdict(replace(default, map=replace(default.map, temporal="ema")))


def test_the_fresh_vm_rerun_repeats_both_committed_benchmarks():
    """docs/results/benchmark/fresh_vm/: every world's and step's figures again; only paths and wall times differ."""
    for fusion in ("variance", "ema"):
        old, new = (json.loads((d / fusion / "summary.json").read_text()) for d in (RUNS, RUNS / "fresh_vm"))
        assert len(new["per_world"]) == 10 and new["aggregate"]["delta_tau"]["median"] is not None
        assert figures_only(old, run_folder="/work/runs/s20/") == figures_only(new, run_folder="/work/runs/s22/"), (
            fusion
        )
        assert old["wall_s"] != new["wall_s"]  # two runs, not one file twice
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert "the same two commands gave both summaries again, every world's and every step's figures" in readme


def _differing(a, b, key=""):
    """The leaf paths where two figure trees differ (list indices kept)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b)) for d in _differing(a.get(k), b.get(k), f"{key}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _differing(x, y, f"{key}[{i}]")]
    return [] if a == b else [key]


def test_the_session26_rerun_differs_only_where_the_readme_says():
    """docs/results/benchmark/session26/ (ac6ab2a, the navigator's path check from the robot on):
    variance repeats every figure; ema every one but world 9's offline trial (path length, replans)."""
    for fusion, expected in (
        ("variance", []),
        ("ema", [".per_world[9].methods.offline.path_length_m[0]", ".per_world[9].methods.offline.replans[0]"]),
    ):
        old, new = (json.loads((d / fusion / "summary.json").read_text()) for d in (RUNS, RUNS / "session26"))
        drop = ("model",)
        assert _differing(figures_only(old, drop, "/work/runs/s20/"), figures_only(new, drop, "/work/runs/s26/")) == (
            expected
        ), fusion
    readme = " ".join((ROOT / "README.md").read_text(encoding="utf-8").split())
    assert "`ema` too but for one trial, world 9's offline one, whose path length and replans changed" in readme
