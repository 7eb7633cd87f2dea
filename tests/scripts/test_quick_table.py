"""The README's run tables (scripts.experiments.quick_table): figures read from step summaries,
one column per run, and the README's "Full run, step by step" table printed from its committed run."""

from __future__ import annotations

import json
from pathlib import Path

from scripts.experiments.quick_table import figures, main, table
from tests.helpers import figures_only

ROOT = Path(__file__).resolve().parents[2]


def _write(run: Path, rel: str, data: dict) -> None:
    (run / rel).parent.mkdir(parents=True, exist_ok=True)
    (run / rel).write_text(json.dumps(data))


def _trials(scenario: str, e_bad: float) -> dict:
    row = {"successes": 4, "trials": 5, "e_bad_pct": {"mean": e_bad}, "path_length_m": {"mean": 20.125}}
    return {"scenario": scenario, "methods": {"offline": row}}


def test_figures_read_each_step_and_skip_missing_ones(tmp_path):
    run = tmp_path / "run"
    _write(run, "collect/summary.json", {"samples": 17549})
    _write(run, "trials/summary.json", _trials("paper_sim", 0.153))
    _write(run, "trials_wsim/summary.json", _trials("paper_sim", 51.19))
    fig = figures(run)
    assert fig == {
        "collect: samples": "17549",
        "trials (paper_sim), offline: success, E_bad, L": "4/5, 0.15 %, 20.12 m",
        "trials (paper_sim, w_sim), offline: success, E_bad, L": "4/5, 51.19 %, 20.12 m",
    }
    _write(run, "map/summary.json", {"delta_tau_by_weights": {"sim": 0.13, "real": 0.2367, "slip": 0.661}})
    assert figures(run)["Δτ sim / real / slip"] == "0.130 / 0.237 / 0.661"


def test_one_column_per_run_and_a_dash_where_a_run_lacks_a_figure(tmp_path):
    old, new = tmp_path / "old", tmp_path / "new"
    _write(old, "collect/summary.json", {"samples": 10})
    _write(new, "collect/summary.json", {"samples": 12})
    _write(new, "trials/summary.json", _trials("quick", 1.0))
    lines = table(old, new).splitlines()
    assert lines[0] == "| figure | before | now |" and lines[2] == "| collect: samples | 10 | 12 |"
    assert lines[3].endswith("| – | 4/5, 1.00 %, 20.12 m |")
    assert table(new).splitlines()[:3] == ["| figure | value |", "| --- | --- |", "| collect: samples | 12 |"]
    assert table(old, new, labels=("a", "b")).startswith("| figure | a | b |")


def test_the_readme_full_run_table_is_printed_from_its_committed_run():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("### Full run, step by step") : readme.index("### Speed")]
    assert table(ROOT / "docs" / "results" / "full_steps").strip() in section


def test_the_readme_campaign_rerun_tables_are_printed_from_its_committed_summary():
    from itertools import takewhile

    from scripts.campaign_report import report_markdown

    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("**Rerun on this machine (this round).**") :]
    summary = json.loads((ROOT / "docs" / "results" / "campaign_this_machine" / "summary.json").read_text())
    report = report_markdown(summary).splitlines()
    for head in (
        "| method | success | E_bad early (%)",
        "| method | success | E_bad (%) | L (m) |",
        "| target | met |",
    ):
        start = next(k for k, line in enumerate(report) if line.startswith(head))
        table = list(takewhile(lambda line: line.startswith("|"), report[start:]))
        assert len(table) >= 3 and "\n".join(table) in section, head


def test_bad_run_folders_get_one_line_and_exit_2(tmp_path, capsys):
    broken = tmp_path / "broken"
    _write(broken, "collect/summary.json", {"samples": 3})
    (broken / "map").mkdir()
    (broken / "map/summary.json").write_text("{not json")
    cases = {
        (str(tmp_path / "missing"),): "is not a folder",
        (str(tmp_path),): "holds none of the step summaries",
        (str(broken),): "a step summary cannot be read",
        ("a", "b", "c"): "expected RUN",
        ("--help",): "expected RUN",
    }
    for args, message in cases.items():
        assert main(list(args)) == 2, args
        out, err = capsys.readouterr()
        assert out == "" and message in err and err.count("\n") == 1, (args, err)


def test_main_prints_the_table_of_a_run(tmp_path, capsys):
    run = tmp_path / "run"
    _write(run, "collect/summary.json", {"samples": 17549})
    assert main([str(run)]) == 0
    assert capsys.readouterr().out == table(run)


def test_the_readme_quick_run_figures_are_those_of_the_committed_run_on_this_vm():
    """README "Quick run at this commit": its right-hand column (a run on the VM before the restart)
    holds every figure of the run committed in docs/results/quick_run/ (the fresh VM, ac6ab2a),
    wall time apart."""
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("### Quick run at this commit") : readme.index("### Full run, step by step")]
    rows = [[c.strip() for c in line.strip("|").split(" | ")] for line in section.splitlines() if line.startswith("| ")]
    readme_figures = {cells[0]: cells[-1] for cells in rows[1:] if cells[0] != "---"}
    committed = figures(ROOT / "docs" / "results" / "quick_run")
    assert set(readme_figures) == set(committed)
    assert {k: v for k, v in readme_figures.items() if k != "wall time"} == {
        k: v for k, v in committed.items() if k != "wall time"
    }


def test_the_campaign_rerun_on_the_fresh_vm_repeats_the_committed_summary():
    """README "Rerun on this machine": the fresh VM's rerun (docs/results/campaign_this_machine/fresh_vm/)
    has every figure of the committed summary, per trial included; only the model's path and wall times differ."""

    here = ROOT / "docs" / "results" / "campaign_this_machine"
    old, new = (json.loads((d / "summary.json").read_text()) for d in (here, here / "fresh_vm"))
    assert sum(len(m["per_trial"]) for m in new["methods"].values()) == 150
    assert figures_only(old, drop_keys=("model",)) == figures_only(new, drop_keys=("model",))
    assert old["model"] != new["model"]


def test_the_camera_k_what_if_table_is_its_two_runs():
    """docs/results/camera_k_whatif/README.md: the table quick_table prints from main's quick run and
    the run with the corrected principal point (a measurement for the next round, not main's figures)."""
    here = ROOT / "docs" / "results" / "camera_k_whatif"
    doc = (here / "README.md").read_text()
    assert table(ROOT / "docs" / "results" / "quick_run", here).strip() in doc
    assert (
        "cx = W/2 + 0.5, cy = H/2 - 0.5" in doc
        and "+ 0.5], [0.0, f, self.height_px / 2 - 0.5]" in (here / "intrinsics.diff").read_text()
    )
