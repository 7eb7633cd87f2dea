"""`go2trav benchmark`: bad input, the commands it runs per world, the figures over worlds, a tiny run."""

from __future__ import annotations

import json
import math

import pytest

from scripts import benchmark
from scripts.cli import build_parser, main


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--worlds", "0"], "--worlds"),
        (["--worlds", "2", "--collect-minutes", "-1"], "--collect-minutes"),
        (["--worlds", "2", "--map-minutes", "nan"], "--map-minutes"),
        (["--worlds", "2", "--views", "0"], "--views"),
        (["--worlds", "2", "--workers", "0"], "--workers"),
        (["--worlds", "2", "--weights", "bogus"], "--weights"),
        (["--worlds", "2", "--backend", "mpi"], "--backend"),
        (["--worlds", "x"], "--worlds"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, flag):
    out = tmp_path / "b"
    assert main(["benchmark", *argv, "--out", str(out)]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and flag in err[0], err
    assert not out.exists()  # refused before any work


def test_a_full_out_folder_is_refused(tmp_path, capsys):
    (tmp_path / "b").mkdir()
    (tmp_path / "b" / "x").write_text("earlier")
    assert main(["benchmark", "--worlds", "1", "--out", str(tmp_path / "b")]) == 2
    assert "--out" in capsys.readouterr().err


def test_each_world_runs_the_users_commands_with_valid_flags(tmp_path):
    spec = benchmark.WorldSpec(
        index=0,
        seed=3,
        scenario=str(tmp_path / "w.yaml"),
        out=str(tmp_path / "w"),
        collect_minutes=0.5,
        views=4,
        max_epochs=5,
        map_minutes=0.2,
        trials=2,
        max_time_s=30.0,
        weights=benchmark.trials_default_weights(),
        config=str(tmp_path / "experiment.yaml"),
    )
    steps = benchmark._world_steps(spec)
    assert [n for n, _ in steps] == ["collect", "train", "map", "trials"]
    for name, argv in steps:
        assert argv[0] == name
        ns = build_parser(name).parse_args(argv)  # every flag exists on the command a user runs
        assert ns.out.startswith(spec.out)
    trials = build_parser("trials").parse_args(steps[3][1])
    assert trials.methods == "oracle,offline,naive" and trials.trials == 2 and trials.max_time == 30.0
    assert trials.model == steps[2][1][steps[2][1].index("--model") + 1]  # map and trials use train's model
    mapped = build_parser("map").parse_args(steps[2][1])
    assert mapped.weights == trials.weights == benchmark.trials_default_weights() == "slip"


def _record(world, dtau, dtau_sim, e_oracle, e_offline, fails):
    methods = {
        "oracle": {"trials": 1, "successes": 1, "e_bad_pct": e_oracle, "failed_plans": [0]},
        "offline": {"trials": 1, "successes": 1, "e_bad_pct": e_offline, "failed_plans": [fails]},
        "naive": {"trials": 1, "successes": 0, "e_bad_pct": 20.0, "failed_plans": [0]},
    }
    return {
        "world": world,
        "delta_tau": dtau,
        "delta_tau_wsim": dtau_sim,
        "methods": methods,
        "offline_minus_oracle_e_bad_pp": e_offline - e_oracle,
    }


def test_figures_over_worlds():
    recs = [
        _record(0, 0.2, 0.1, 0.0, 1.0, 0),
        _record(1, 0.4, 0.1, 0.0, 5.0, 10),
        _record(2, 0.6, 0.2, 1.0, 3.5, 3),
        {"world": 3, "error": "collect: boom", "wall_s": 4.0, "steps": [{"step": "collect", "wall_s": 4.0, "rc": 1}]},
    ]
    recs[0].update(wall_s=20.0, steps=[{"step": "collect", "wall_s": 12.0, "rc": 0}])
    a = benchmark.aggregate(recs)
    assert a["step_wall_s"]["collect"]["median"] == 8.0 and a["world_wall_s"]["median"] == 12.0
    assert a["worlds"] == 4 and a["worlds_failed"] == 1
    assert a["delta_tau"]["n"] == 3 and math.isclose(a["delta_tau"]["median"], 0.4)
    assert a["delta_tau"]["iqr"] == pytest.approx([0.3, 0.5])
    assert a["offline_minus_oracle_e_bad_pp"]["median"] == pytest.approx(2.5)
    assert (a["offline_within_worlds"], a["offline_within_of"]) == (2, 3)  # 1.0 and 2.5 pp, not 5.0
    off = a["methods"]["offline"]
    assert off["successes"] == 3 and off["trials"] == 3 and off["failed_plans_per_trial"]["median"] == 3.0
    assert a["methods"]["naive"]["success_rate"] == 0.0


@pytest.mark.slow
def test_one_world_on_a_tiny_budget_through_the_cli(tmp_path):
    out = tmp_path / "bench"
    argv = ["benchmark", "--worlds", "1", "--seed", "2", "--collect-minutes", "0.5", "--views", "4"]
    argv += ["--max-epochs", "5", "--map-minutes", "0.3", "--max-time", "15", "--no-progress", "--out", str(out)]
    assert main(argv) == 0
    s = json.loads((out / "summary.json").read_text())
    assert (out / "worlds" / "world_00.yaml").is_file() and s["worlds"][0]["generator_seed"] == 2000
    w = s["per_world"][0]
    assert "error" not in w and [st["step"] for st in w["steps"]] == ["collect", "train", "map", "trials"]
    assert -1.0 <= w["delta_tau"] <= 1.0 and w["delta_tau_wsim"] is not None
    assert set(w["methods"]) == {"oracle", "offline", "naive"}
    assert all(m["trials"] == 1 for m in w["methods"].values())
    assert s["aggregate"]["delta_tau"]["median"] == w["delta_tau"]
    assert [json.loads(ln) for ln in (out / "worlds.jsonl").read_text().splitlines()] == [w]
    for f in ("report.md", "benchmark.png", "config.yaml", "world_00/trials/paths.png", "world_00/log.txt"):
        assert (out / f).stat().st_size > 0
    assert "Generated-worlds benchmark" in (out / "report.md").read_text()


@pytest.mark.parametrize("quick", [False, True])
def test_reproduce_runs_three_worlds_in_full_mode_only(tmp_path, monkeypatch, quick):
    from scripts import reproduce

    steps = {}

    def fake_step(name, argv, log, prefix="reproduce"):
        steps[name] = argv
        if name == "benchmark":  # what the command writes, so that the report can include it
            out = argv[argv.index("--out") + 1]
            (tmp_path / "r" / "benchmark").mkdir(parents=True)
            (tmp_path / "r" / "benchmark" / "report.md").write_text("# Generated\n\n| world | Delta tau |\n")
            assert out == str(tmp_path / "r" / "benchmark")
        log.append({"step": name, "argv": argv, "rc": 0, "wall_s": 0.0})
        return True

    monkeypatch.setattr(reproduce, "_step", fake_step)
    assert main(["reproduce", *(["--quick"] if quick else []), "--out", str(tmp_path / "r")]) == 0
    report = (tmp_path / "r" / "report.md").read_text()
    if quick:
        assert "benchmark" not in steps and "Generated worlds" not in report
    else:
        argv = steps["benchmark"]
        assert argv[argv.index("--worlds") + 1] == "3"
        build_parser("benchmark").parse_args(argv)
        assert "## Generated worlds" in report and "| world | Delta tau |" in report


def test_a_config_tree_reaches_the_steps_and_defaults_stay_out(tmp_path):
    import yaml

    from scripts.config import ExperimentConfig, build_experiment

    assert benchmark.step_config(ExperimentConfig(seed=5), tmp_path) is None  # seed: each world sets it
    exp = build_experiment({"costmap": {"lethal_tau": 0.2}, "scenario": "quick"})
    path = benchmark.step_config(exp, tmp_path)
    tree = yaml.safe_load(open(path))
    assert "scenario" not in tree and "seed" not in tree
    assert build_experiment(tree).costmap.lethal_tau == 0.2


def test_a_seed_without_a_valid_world_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    from envs.world import generator

    def never(seed, config=generator.GeneratorConfig(), accept=None):
        raise generator.GenerationError(f"seed {seed}: no draw passed in 200 attempts (last: x)")

    monkeypatch.setattr(generator, "generate_scenario", never)
    assert main(["benchmark", "--worlds", "1", "--seed", "7", "--out", str(tmp_path / "b")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and "--seed 7" in err[0] and "7000" in err[0]
