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
