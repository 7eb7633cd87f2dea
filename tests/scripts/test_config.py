"""One experiment tree: YAML sets every package's values, config.yaml reruns a run, errors name the key."""

from __future__ import annotations

import dataclasses
import json

import pytest
import yaml

from scripts.cli import main
from scripts.config import ExperimentConfig, build_experiment
from scripts.errors import UserError
from tests.helpers import trial_metrics, trial_rows, trials_argv


def test_yaml_reaches_ema_alpha_rho_max_lethal_tau_and_weights(tmp_path):
    p = tmp_path / "exp.yaml"
    p.write_text(
        yaml.safe_dump(
            {
                "map": {"ema_alpha": "0.2", "weights": [1, 0, 1, 0, 0]},
                "continual": {"rho_max": 0.01},
                "costmap": {"lethal_tau": 0.07},
                "navigator": {"planner": {"cost_penalty": 3.0}},
            }
        )
    )
    exp = build_experiment(yaml.safe_load(p.read_text()))
    assert exp.map.ema_alpha == 0.2 and exp.map.weights == (1.0, 0.0, 1.0, 0.0, 0.0)
    assert exp.continual.rho_max == 0.01 and exp.costmap.lethal_tau == 0.07
    assert exp.costmap.cost_inflation_m == ExperimentConfig().costmap.cost_inflation_m  # untouched keys keep theirs
    assert exp.navigator.planner.cost_penalty == 3.0
    assert exp.navigator.planner.max_planning_time_s == ExperimentConfig().navigator.planner.max_planning_time_s
    # through the CLI: the trial specs carry them, the summary and config.yaml record them
    out = tmp_path / "run"
    assert (
        main(
            [
                "trials",
                "--config",
                str(p),
                "--scenario",
                "quick",
                "--methods",
                "naive",
                "--trials",
                "1",
                "--max-time",
                "2",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    spec = trial_rows(out)[0]["spec"]["experiment"]
    assert spec["map"]["ema_alpha"] == 0.2 and spec["continual"]["rho_max"] == 0.01
    summary = json.loads((out / "summary.json").read_text())
    assert summary["lethal_tau"] == 0.07 and summary["weights"] == [1.0, 0.0, 1.0, 0.0, 0.0]
    written = yaml.safe_load((out / "config.yaml").read_text())
    assert written["command"] == "trials" and written["map"]["ema_alpha"] == 0.2
    # a flag given on the command line beats the file
    assert (
        main(
            [
                "trials",
                "--config",
                str(p),
                "--scenario",
                "quick",
                "--methods",
                "naive",
                "--trials",
                "1",
                "--max-time",
                "2",
                "--lethal-tau",
                "0.03",
                "--out",
                str(tmp_path / "flag"),
            ]
        )
        == 0
    )
    assert json.loads((tmp_path / "flag" / "summary.json").read_text())["lethal_tau"] == 0.03


def test_trials_rerun_from_config_yaml_give_identical_metrics(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(trials_argv(trials=1, seed=4, max_time_s=12) + ["--lethal-tau", "0.04", "--out", str(a)]) == 0
    assert main(["trials", "--config", str(a / "config.yaml"), "--out", str(b)]) == 0
    assert trial_metrics(a) == trial_metrics(b) and len(trial_metrics(a)) == 2
    assert (a / "config.yaml").read_text() == (b / "config.yaml").read_text()  # so b's reruns as a's did


@pytest.mark.parametrize(
    "tree, key",
    [
        ({"map": {"ema_alpha": "fast"}}, "map.ema_alpha"),
        ({"map": {"emaalpha": 0.1}}, "map.emaalpha"),
        ({"costmap": 3}, "costmap"),
        ({"continual": {"rho_max": -1}}, "rho_max"),
    ],
)
def test_bad_keys_are_named(tree, key):
    with pytest.raises(UserError, match=key.replace(".", r"\.")):
        build_experiment(tree)


def test_bad_config_file_exits_2_with_one_line(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("map:\n  ema_alpha: fast\n")
    assert main(["trials", "--config", str(p), "--methods", "naive", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "map.ema_alpha" in err[0] and "fast" in err[0]
    other = tmp_path / "other.yaml"
    other.write_text("command: walk\nargs: {}\n")
    assert main(["trials", "--config", str(other), "--out", str(tmp_path / "y")]) == 2


def test_trials_flag_defaults_agree_with_the_tree():
    """A flag bound to a tree key has the tree's default (the one exception: trials fuse slip by default)."""
    from scripts.cli import build_parser
    from scripts.config import resolve
    from scripts.trials import CONFIG_BINDINGS

    args = build_parser("trials").parse_args(["trials", "--out", "x"])
    exp = resolve(args, CONFIG_BINDINGS, explicit=set(), file_tree={})
    default = ExperimentConfig()
    assert exp.trials == default.trials and exp.costmap == default.costmap
    assert (exp.scenario, exp.seed) == (default.scenario, default.seed)
    assert exp.map.weights == (1.0, 0.0, 0.0, 0.0, 0.0) != default.map.weights  # --weights slip


def test_the_compiled_config_file_selects_both_compiled_paths():
    """configs/compiled.yaml (README "Two GRF estimates, one equation") sets the compiled
    controller and the compiled GRF estimate, and nothing else of the tree."""
    from pathlib import Path

    from scripts.config import load_yaml

    data = load_yaml(Path(__file__).resolve().parents[2] / "configs" / "compiled.yaml")
    exp = build_experiment(data)
    assert exp.controller.backend == "compiled" and exp.contacts.grf.backend == "compiled"
    default = ExperimentConfig()
    assert exp == dataclasses.replace(
        default,
        controller=dataclasses.replace(default.controller, backend="compiled"),
        contacts=dataclasses.replace(
            default.contacts, grf=dataclasses.replace(default.contacts.grf, backend="compiled")
        ),
    )


#: commands with their own --config format (plan: costmap/lattice sections; stream: StreamStudyConfig;
#: train: regressor sections)
OWN_CONFIG = ("plan", "stream", "train")


@pytest.mark.parametrize("command", ["collect", "walk", "world", "rl", "trials", "campaign"])
def test_a_configs_scenario_is_the_world_the_command_runs_in(command, tmp_path):
    """`scenario:` and `seed:` in an experiment YAML reach every command with --scenario or --seed
    (collect, walk, world and rl ignored them, map the seed); --scenario given still wins."""
    from scripts.cli import build_parser, parse_checked
    from scripts.config import experiment_scenario, experiment_seed

    (tmp_path / "exp.yaml").write_text(
        "scenario: quick\nseed: 7\ntrials: {methods: [oracle]}\ncampaign: {methods: [oracle]}\n"
    )
    need = {
        "collect": ["--minutes", "0.1"],
        "walk": ["--cmd", "0.5,0,0", "--duration", "1"],
        "rl": ["--steps", "10"],
    }.get(command, [])
    base = [command, *need, "--config", str(tmp_path / "exp.yaml"), "--out", str(tmp_path / "out")]
    args = parse_checked(build_parser(command), command, base)
    assert experiment_scenario(args) == "quick"
    if hasattr(args, "seed"):
        assert experiment_seed(args) == 7
    given = parse_checked(build_parser(command), command, [*base, "--scenario", "stream"])
    assert experiment_scenario(given) == "stream"


def test_every_command_with_a_scenario_or_seed_flag_binds_the_trees():
    import importlib

    from scripts.cli import COMMANDS, build_parser

    for command, (module_name, _) in COMMANDS.items():
        sub = build_parser(command)._subparsers._group_actions[0].choices[command]
        if command in OWN_CONFIG or command in ("reproduce", "benchmark"):  # fixed plans, seeds per step
            continue
        bindings = getattr(importlib.import_module(module_name), "CONFIG_BINDINGS", {})
        for key in ("scenario", "seed"):
            if any(a.dest == key for a in sub._actions):
                assert bindings.get(key, (None,))[0] == key, (command, key)


def test_an_older_run_config_reruns_in_the_world_it_walked(tmp_path):
    """A collect config.yaml from before collect bound the tree's scenario and seed: the tree holds
    the defaults (paper_sim, 0), args the world walked and the route's seed (quick, 4); the rerun
    walks quick on route 4."""
    from scripts.cli import build_parser, parse_checked
    from scripts.config import experiment_scenario, experiment_seed

    old = tmp_path / "config.yaml"
    old.write_text("command: collect\nscenario: paper_sim\nseed: 0\nargs: {scenario: quick, minutes: 0.1, seed: 4}\n")
    args = parse_checked(
        build_parser("collect"), "collect", ["collect", "--config", str(old), "--out", str(tmp_path / "o")]
    )
    assert experiment_scenario(args) == "quick" and experiment_seed(args) == 4
