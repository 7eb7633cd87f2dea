"""Issue 22's target table reads each figure from its component and compares it with its bound."""

import json

import pytest

from scripts import bench
from scripts.bench_targets import SPEED_COMPONENTS, TARGETS, main, speed_targets, targets_markdown


def _components(walk_rtf=8.0, cold_ms=14.0, steps=120.0):
    loc = {"walk_rtf_median": 14.0, "bare_step_rtf_median": 20.0, "walk_vs_own_physics": 0.7}  # 70 %: met
    sim = {"walk_rtf_median": 13.0, "bare_step_rtf_median": 20.0, "walk_vs_own_physics": 0.3}
    loc["compiled"] = {"walk_rtf_median": 30.0, "bare_step_rtf_median": 20.0, "walk_vs_own_physics": 0.45}
    sim["compiled"] = {"walk_rtf_median": 27.0, "bare_step_rtf_median": 18.0, "walk_vs_own_physics": 0.72}
    return {
        "locomotion": {"flat": loc, "paper_sim": sim},
        "walk": {"walk_command_rtf_median": walk_rtf},
        "closed_loop": {
            "closed_loop_rtf_median": 4.3,
            "closed_loop_vs_bare": 0.215,  # 4.3x over bare stepping at 20x
            "walk_rtf_median": 17.2,
            "perception_share_median": 0.3,
            "replanning_share_median": 0.05,
        },
        "planning": {"lattice": {"plan_ms_cold": cold_ms, "plan_ms_median": 2.2}, "maze": {"plan_ms_cold": 9.6}},
        "env": {"no_camera": {"steps_per_s_median": steps}},
    }


def test_each_target_reads_its_figure_and_bound():
    rows = speed_targets(_components())
    assert len(rows) == len(TARGETS) == 18
    by = {r["measure"].split(" (")[0]: r for r in rows}
    walking = [70.0, 65.0, 70.0, 30.0, 150.0, 150.0, 45.0, 72.0]  # reference, then compiled
    assert [r["measured"] for r in rows] == walking + [8.0, 4.3, 21.5, 25.0, 30.0, 5.0, 14.0, 2.2, 9.6, 120.0]
    assert [r["met"] for r in rows] == [True, False, True, False, True, True, False, True] + [
        False,
        False,
        None,  # the closed loop's two ratios to the same run's ceilings: shown, no target of their own
        None,
        False,
        True,
        True,
        True,
        True,
        False,
    ]
    assert by["`walk` command, quick, 0.5 m/s"]["target"] == ">= 10"
    assert by["controller-only walking / its own physics, paper_sim"]["target"] == ">= 70"
    assert by["compiled controller walking / its own physics, paper_sim"]["measured"] == 72.0
    assert rows[14]["target"] == "<= 30" and rows[12]["unit"] == "%"
    assert rows[10]["target"] == rows[11]["target"] == "–" and rows[10]["unit"] == "%"
    table = targets_markdown(rows)
    assert (
        "| closed loop / bare stepping in the same run, paper_sim (`closed_loop`, `closed_loop_vs_bare`) | – | 21.5 % | no target |"
        in table
    )


@pytest.mark.parametrize("walk_rtf, met", [(9.99, False), (10.0, True), (12.0, True)])
def test_at_least_bounds_are_inclusive(walk_rtf, met):
    assert speed_targets(_components(walk_rtf=walk_rtf))[8]["met"] is met


def test_at_most_bounds_are_inclusive():
    assert speed_targets(_components(cold_ms=30.0))[14]["met"] is True
    assert speed_targets(_components(cold_ms=30.01))[14]["met"] is False


def test_the_tables_judge_and_print_the_unrounded_figure():
    """A walk at 9.997x is not 10x: rounded to two decimals it would read, and pass, as 10."""
    from scripts.bench_targets import controllers_markdown, runs_markdown

    runs = [speed_targets(_components(walk_rtf=v)) for v in (9.996, 9.997, 9.998)]
    walk_row = next(line for line in runs_markdown(runs).splitlines() if line.startswith("| `walk`"))
    assert "| 9.997 x real time | 9.996-9.998 | 9.996, 9.997, 9.998 | **no** |" in walk_row
    by = controllers_markdown({"`--controller reference`": runs})
    assert "9.997 x real time (9.996-9.998) | **no** |" in by
    assert "| 9.996 x real time | **no** |" in targets_markdown(runs[0])


def test_a_missing_component_is_not_run_not_failed():
    c = _components()
    del c["env"]
    row = speed_targets(c)[-1]
    assert row["measured"] is None and row["met"] is None
    assert "not run" in targets_markdown([row])


def test_the_speed_group_runs_every_target_component_and_writes_the_table(tmp_path, monkeypatch):
    ran = []

    def fake(name):
        def run(_args):
            ran.append(name)
            return _components()[name]

        return run

    monkeypatch.setattr(
        bench.importlib,
        "import_module",
        lambda mod: type("M", (), {"bench": staticmethod(fake(mod.split("bench_")[-1]))}),
    )
    out = tmp_path / "speed.json"
    args = type("A", (), {"component": "speed", "out": str(out), "repeats": 3, "quick": False})()
    assert bench.run(args) == 0
    assert tuple(ran) == SPEED_COMPONENTS
    results = json.loads(out.read_text())
    assert results["targets"] == speed_targets(_components())
    md = (tmp_path / "speed.md").read_text()
    assert "| `walk` command, quick, 0.5 m/s (`walk`) | >= 10 x real time | 8 x real time | **no** |" in md
    assert "`walk`, `closed_loop` and `env` rows: reference (`--controller`)" in md  # no tree: the default
    assert results["controller"] == "reference"
    # what else the machine did, per component and for the run; the table's heading says it
    assert set(results["components"]["walk"]["machine_load"]) >= {"steal_s", "other_cpu_s", "other_cores_busy"}
    load = results["machine"]["load"]
    assert f"The machine while it ran (`machine.load`): steal {load['steal_s']:g} s" in md


def test_the_printer_reads_a_bench_file_and_names_a_bad_one(tmp_path, capsys):
    f = tmp_path / "b.json"
    f.write_text(json.dumps({"components": _components()}))
    assert main([str(f)]) == 0
    assert "| closed loop" in capsys.readouterr().out
    assert main([str(tmp_path / "missing.json")]) == 2
    assert capsys.readouterr().err.startswith("bench_json: cannot read")
    # a run that recorded the machine's load: one line per file after the table
    load = {"wall_s": 60.0, "steal_s": 2.5, "other_cpu_s": 30.0, "other_cores_busy": 0.5, "cpu_count": 2}
    g = tmp_path / "loaded.json"
    g.write_text(json.dumps({"components": _components(), "machine": {"load": load}}))
    assert main([str(f), str(g)]) == 0
    out = capsys.readouterr().out
    assert out.endswith(f"- `{g}`: steal 2.5 s, other processes 30 CPU s (0.5 cores busy on average), 2 CPUs\n")
    assert f"`{f}`" not in out  # it recorded none
    g.write_text(json.dumps({"components": _components(), "machine": {"load": {"steal_s": 1.0}}}))
    assert main([str(g)]) == 2  # a load without its figures: named, not a traceback
    assert capsys.readouterr().err.startswith(f"bench_json: cannot read {str(g)!r}")


def test_several_runs_give_the_median_range_and_each_value(tmp_path, capsys):
    files = []
    for k, walk in enumerate((7.0, 11.0, 10.5)):
        f = tmp_path / f"run{k}.json"
        f.write_text(json.dumps({"components": _components(walk_rtf=walk)}))
        files.append(str(f))
    assert main(files) == 0
    out = capsys.readouterr().out
    assert "| median of 3 runs |" in out
    # median 10.5 meets ">= 10" although one run did not
    assert (
        "| `walk` command, quick, 0.5 m/s (`walk`) | >= 10 x real time | 10.5 x real time | 7-11 | 7, 11, 10.5 | yes |"
        in out
    )


def test_runs_grouped_by_controller_give_each_groups_medians(tmp_path, capsys):
    """``--by-controller``: the rows measured with the run's controller (walk, closed loop, env)
    take each group's median; the others (both controllers' walking, planning) pool every run."""
    files = []
    for k, (controller, walk) in enumerate((("reference", 5.0), ("compiled", 7.0), ("compiled", 9.0), (None, 4.0))):
        f = tmp_path / f"run{k}.json"
        data = {"components": _components(walk_rtf=walk)}
        if controller is not None:  # a file of an earlier version names none: the reference
            data["controller"] = controller
        f.write_text(json.dumps(data))
        files.append(str(f))
    assert main(["--by-controller", *files]) == 0
    out = capsys.readouterr().out
    assert (
        "| `--controller reference` (2 runs): median (range) | `--controller compiled` (2 runs): median (range) |"
        in out
    )
    walk_row = next(line for line in out.splitlines() if line.startswith("| `walk` command"))
    assert "| 4.5 x real time (4-5) | 8 x real time (7-9) | **no** / **no** |" in walk_row
    flat_row = next(
        line for line in out.splitlines() if line.startswith("| controller-only walking / bare stepping, flat")
    )
    assert flat_row.count("70 % (70-70), all 4 runs") == 2
    # a run with the compiled GRF estimate (``grf_backend``) is a group of its own
    extra = tmp_path / "run_grf.json"
    extra.write_text(
        json.dumps({"components": _components(walk_rtf=11.0), "controller": "compiled", "grf_backend": "compiled"})
    )
    assert main(["--by-controller", *files, str(extra)]) == 0
    out = capsys.readouterr().out
    assert "| `--controller compiled` + `contacts.grf.backend: compiled` (1 runs): median (range) |" in out
    walk_row = next(line for line in out.splitlines() if line.startswith("| `walk` command"))
    assert "| 11 x real time (11-11) | **no** / **no** / yes |" in walk_row
    assert "met (reference, compiled, compiled + contacts.grf.backend: compiled)" in out
