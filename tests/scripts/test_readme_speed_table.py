"""The README's speed table (and each round's in docs/performance.md) is the one that
``scripts.bench_targets`` prints from the committed bench runs, not figures typed in by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

from scripts.bench_targets import main

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "docs" / "bench"


def _printed(capsys, argv: list[str]) -> str:
    assert main(argv) == 0
    return capsys.readouterr().out


def _by_controller(capsys, runs: Path) -> str:
    files = [str(f) for kind in ("reference", "controller", "full") for f in sorted(runs.glob(f"speed_{kind}*.json"))]
    assert len(files) == 9
    table = _printed(capsys, ["--by-controller", *files])
    assert table.count("\n") == 18  # header, rule and the 16 targets
    return table


@pytest.mark.parametrize(
    ("round_dir", "docs"),
    [
        ("fourteenth_round", ("README.md", "docs/performance.md")),
        ("thirteenth_round", ("docs/performance.md",)),
        ("tenth_round", ("docs/performance.md",)),
        ("ninth_round", ("docs/performance.md",)),
        ("eighth_round", ("docs/performance.md",)),
    ],
)
def test_the_speed_tables_are_printed_from_the_committed_runs(capsys, round_dir, docs):
    table = _by_controller(capsys, BENCH / round_dir)
    for doc in docs:
        assert table in (ROOT / doc).read_text(encoding="utf-8"), doc


@pytest.mark.parametrize("round_dir", ["thirteenth_round", "tenth_round", "ninth_round"])
def test_each_rounds_before_and_after_tables_are_printed_from_its_runs(capsys, round_dir):
    """The previous round's code and this round's, alternating, with both compiled paths."""
    runs = BENCH / round_dir
    perf = (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
    for pattern in ("speed_old_full*.json", "speed_full*.json"):
        files = sorted(str(f) for f in runs.glob(pattern))
        assert len(files) == 3
        assert _printed(capsys, files) in perf, pattern


def test_the_later_series_and_its_machine_load_are_printed_from_its_runs(capsys, monkeypatch):
    """The fourteenth round's second series, with the machine's load the bench recorded, as
    docs/performance.md quotes it (the paths as its command gives them, from the repository root)."""
    monkeypatch.chdir(ROOT)
    files = [f"docs/bench/fourteenth_round/later_speed_full{k}.json" for k in (1, 2, 3)]
    table = _printed(capsys, files)
    assert "The machine while each run ran (`machine.load`):" in table
    assert table in (ROOT / "docs" / "performance.md").read_text(encoding="utf-8")
