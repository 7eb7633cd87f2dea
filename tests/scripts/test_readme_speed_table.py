"""The README's speed table (and the eighth round's in docs/performance.md) is the one that
``scripts.bench_targets`` prints from the committed bench runs, not figures typed in by hand."""

from __future__ import annotations

from pathlib import Path

from scripts.bench_targets import main

ROOT = Path(__file__).resolve().parents[2]
RUNS = ROOT / "docs" / "bench" / "eighth_round"


def test_the_speed_tables_are_printed_from_the_committed_runs(capsys):
    files = [str(f) for kind in ("reference", "controller", "full") for f in sorted(RUNS.glob(f"speed_{kind}*.json"))]
    assert len(files) == 9
    assert main(["--by-controller", *files]) == 0
    table = capsys.readouterr().out
    assert table.count("\n") == 18  # header, rule and the 16 targets
    for doc in ("README.md", "docs/performance.md"):
        assert table in (ROOT / doc).read_text(encoding="utf-8"), doc
