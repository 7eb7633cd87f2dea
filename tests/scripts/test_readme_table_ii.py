"""README Table II is what ``scripts.experiments.stream_readme`` prints from the committed runs'
summaries (``docs/results/table_ii/``), not figures typed in by hand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from scripts.experiments.stream_readme import ablation_table, kind_table, readme_table

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "docs" / "results" / "table_ii"
README = (ROOT / "README.md").read_text()
TABLE_II = README[README.index("### Table II: continual learning") :]


def _summary(name: str) -> dict:
    return json.loads((RUNS / name / "summary.json").read_text())


def _both(study: str) -> dict:
    return {s: _summary(f"{study}_{s}") for s in ("stream", "stream_gentle")}


@pytest.mark.parametrize("study", ["refit", "paper", "quick"])
def test_each_table_ii_is_printed_from_its_committed_runs(study):
    block = "\n".join(readme_table(_both(study)))
    assert block in TABLE_II, f"README Table II ({study}) differs from stream_readme's output; reprint it"


def test_the_candidates_by_kind_and_the_ablation_are_printed_from_the_committed_runs():
    assert "\n".join(kind_table(_both("refit"))) in TABLE_II
    rows = {
        "paper protocol": _summary("paper_stream"),
        "+ floor fit split replayed": _summary("floor_stream"),
        "+ refits every third opportunity (the headline)": _summary("refit_stream"),
    }
    assert "\n".join(ablation_table(rows)) in TABLE_II


def test_the_committed_runs_are_the_studies_the_readme_names():
    """Each stored summary ran the design its README table claims (seeds, orders, config)."""
    for name in ("refit", "paper", "floor"):
        for s in ("stream", "stream_gentle") if name != "floor" else ("stream",):
            summary = _summary(f"{name}_{s}")
            assert summary["scenario"] == s and summary["seeds"] == [42, 43, 44, 45, 46]
            assert len(summary["orders"]) == 3 and summary["sensitivity"] == []
            cfg = summary["config"]
            assert cfg["replay_initial"] is (name != "paper")
            assert cfg["continual"]["refit_every"] == (3 if name == "refit" else 0)
    for s in ("stream", "stream_gentle"):  # make demo's stream: two seeds, one order, the sensitivity table
        quick = _summary(f"quick_{s}")
        assert quick["seeds"] == [42, 43] and len(quick["orders"]) == 1 and quick["sensitivity"]


def _float_path(study: str) -> dict:
    return {f"{s} (ATen default)": _summary(f"{study}_{s}") for s in ("stream", "stream_gentle")}


@pytest.mark.parametrize("study", ["aten_default", "quick_aten_default", "paper_aten_default"])
def test_the_float_path_sensitivity_is_printed_from_its_committed_runs(study):
    assert "\n".join(readme_table(_float_path(study))) in TABLE_II


def test_the_float_path_runs_change_nothing_but_the_kernels():
    """Same recording, config, seeds, orders and calibrated lr as the run each one repeats."""
    for base, other in (("refit", "aten_default"), ("quick", "quick_aten_default"), ("paper", "paper_aten_default")):
        for s in ("stream", "stream_gentle"):
            a, b = _summary(f"{base}_{s}"), _summary(f"{other}_{s}")
            # the paper-protocol pair: recorded anew on the fresh VM, so another path (runs.txt)
            for key in ("config", "seeds", "scenario") + (("data",) if base != "paper" else ()):
                assert a[key] == b[key], (base, s, key)
            assert a["n_stream"] == b["n_stream"] and a["n_anchor"] == b["n_anchor"], (base, s)
            assert [o["order"] for o in a["orders"]] == [o["order"] for o in b["orders"]]
            assert a["calibration"]["lr_used"] == b["calibration"]["lr_used"]


def test_the_readme_float_path_verdicts_are_the_runs():
    """The prose under the float-path table: on the plain kernels `stream` misses the promotion and
    adaptation targets and `stream_gentle` meets every target, the reverse of the headline's misses."""
    t = {s: _summary(f"aten_default_{s}")["all_orders"]["target"] for s in ("stream", "stream_gentle")}
    head = {s: _summary(f"refit_{s}")["all_orders"]["target"] for s in ("stream", "stream_gentle")}
    assert not t["stream"]["meets_promotion_target"] and not t["stream"]["meets_adapt_target"]
    assert all(t["stream_gentle"][k] for k in ("meets_promotion_target", "meets_adapt_target", "meets_anchor_target"))
    assert head["stream"]["meets_promotion_target"] and not head["stream_gentle"]["meets_promotion_target"]
    claim = "on the plain kernels, `stream` misses the promotion and adaptation targets and `stream_gentle` meets every target"
    assert claim in " ".join(TABLE_II.split())


def test_the_readme_paper_protocol_float_path_verdicts_are_the_runs():
    """ "each stream meets and misses the same targets" on both paths, and CL-P "hardly learns"."""
    for s in ("stream", "stream_gentle"):
        head = _summary(f"paper_{s}")["all_orders"]["target"]
        plain = _summary(f"paper_aten_default_{s}")["all_orders"]["target"]
        verdicts = [k for k in head if k.startswith("meets_")]
        assert verdicts and {k: head[k] for k in verdicts} == {k: plain[k] for k in verdicts}, s
        assert max(head["adapt_ratio"], plain["adapt_ratio"]) < 0.1, s
    assert "each stream meets and misses the same targets" in " ".join(TABLE_II.split())
