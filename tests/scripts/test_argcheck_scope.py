"""scripts.argcheck_scope: a flag given where it does nothing is refused; given where it applies,
it passes. The refusals go through the CLI in the bad-input table (``bad_input_command_cases``);
here each rule's other side, modes set by a ``--config``, and the rules' own names."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from scripts.argcheck_scope import SCOPE
from scripts.cli import build_parser, parse_checked
from scripts.errors import UserError

ROOT = Path(__file__).resolve().parents[2]
LATTICE = ROOT / "tests" / "data" / "nav2_lattice" / "5cm_0.5m_diff.json"


def _parse(argv: list[str]) -> argparse.Namespace:
    return parse_checked(build_parser(argv[0]), argv[0], argv)  # a fresh parser: --config sets its defaults


@pytest.fixture
def paths(tmp_path, tiny_model_path):
    (tmp_path / "data" / "initial").mkdir(parents=True)  # a --data folder without DATA/anchor
    np.savez(tmp_path / "costmap.npz", tau=np.ones((30, 30)), origin_xy=np.zeros(2), resolution_m=0.1)
    (tmp_path / "retention.yaml").write_text("campaign: {retention_scenario: paper_sim}\n")
    (tmp_path / "naive_only.yaml").write_text("trials: {methods: [naive]}\n")
    run = tmp_path / "train"  # clp and replay also need the train run's files beside the model
    run.mkdir()
    model = run / "model.pt"
    model.write_bytes(Path(tiny_model_path).read_bytes())
    for name in ("report.json", "split.npz"):
        (run / name).write_bytes(b"")
    return {"d": str(tmp_path), "out": str(tmp_path / "out"), "model": str(model), "lattice": str(LATTICE)}


APPLIES = [
    ("stream-anchor-fraction", ["stream", "--data", "{d}/data", "--anchor-fraction", "0.3"]),
    ("stream-order-recorded", ["stream", "--scenario", "stream", "--order", "ice,grass,gravel"]),
    ("stream-initial-recording", ["stream", "--recording", "{d}/data", "--initial-surface", "floor"]),
    ("plan-time-sampling", ["plan", "--oracle", "--planner", "bitstar", "--time-limit", "2"]),
    (
        "plan-radius-sampling",
        ["plan", "--oracle", "--planner", "aorrtc", "--turning-radius", "1", "--motion-model", "omni"],
    ),
    ("plan-oracle-cells", ["plan", "--oracle", "--resolution", "0.2", "--unfavorable-tau", "0.3"]),
    ("plan-generated", ["plan", "--oracle", "--headings", "8", "--turning-radius", "1", "--motion-model", "omni"]),
    (
        "plan-file",
        ["plan", "--costmap", "{d}/costmap.npz", "--start", "1,1,0", "--goal", "2,2,0", "--primitives", "{lattice}"],
    ),
    ("trials-learned", ["trials", "--methods", "naive,offline", "--model", "{model}"]),
    ("trials-learned-map", ["trials", "--methods", "clp", "--model", "{model}", "--weights", "sim", "--paper"]),
    ("campaign-learned", ["campaign", "--methods", "clp", "--model", "{model}"]),
    (
        "campaign-retention",
        ["campaign", "--methods", "oracle", "--retention-scenario", "quick", "--retention-trials", "2"],
    ),
    (
        "campaign-retention-in-config",
        ["campaign", "--config", "{d}/retention.yaml", "--methods", "oracle", "--retention-trials", "2"],
    ),
    ("walk-seed-random", ["walk", "--random-commands", "--duration", "1", "--no-foot-sensor", "--seed", "3"]),
    ("walk-seed-sensor", ["walk", "--cmd", "0.5,0,0", "--duration", "1", "--seed", "3"]),
    ("bench-controller-walk", ["bench", "walk", "--controller", "compiled"]),
    ("bench-controller-speed", ["bench", "speed", "--controller", "compiled"]),
    ("bench-controller-all", ["bench", "--controller", "compiled"]),
    ("rl-map-env", ["rl", "--steps", "10", "--env", "Go2TerrainMap-v0", "--model", "{model}"]),
]


@pytest.mark.parametrize("case_id, argv", APPLIES, ids=[c[0] for c in APPLIES])
def test_a_flag_given_where_it_applies_passes(case_id, argv, paths):
    args = _parse([a.format(**paths) for a in argv] + ["--out", paths["out"]])
    assert args.experiment is not None
    assert not Path(paths["out"]).exists()  # checking writes nothing


def test_the_mode_a_config_sets_is_the_one_checked(paths):
    """trials.methods from --config has no learned method: --model would do nothing."""
    with pytest.raises(UserError, match="--model applies to the learned methods"):
        _parse(
            ["trials", "--config", f"{paths['d']}/naive_only.yaml", "--model", paths["model"], "--out", paths["out"]]
        )


def test_methods_a_config_sets_need_no_model_they_do_not_use(paths):
    """trials.methods [naive] in --config: no --model needed (the check used the flag's default)."""
    _parse(["trials", "--config", f"{paths['d']}/naive_only.yaml", "--out", paths["out"]])


def test_a_default_is_not_a_flag_given(paths):
    """The rules look at flags on the command line only: every flag with a default stays quiet."""
    for argv in (
        ["plan", "--oracle"],  # --time-limit's default with the lattice
        ["trials", "--methods", "oracle"],
        ["campaign", "--methods", "oracle"],  # --retention-trials' default without a retention scenario
        ["stream", "--synthetic"],  # --anchor-fraction's and --initial-surface's defaults
    ):
        _parse(argv + ["--out", paths["out"]])


@pytest.mark.parametrize("command", sorted(SCOPE))
def test_every_rule_names_flags_of_its_command(command):
    dests = {a.dest for a in build_parser(command)._subparsers._group_actions[0].choices[command]._actions}
    for rule in SCOPE[command]:
        assert set(rule.flags) <= dests, (command, rule.flags)


def test_the_readme_names_every_rule():
    """README "Errors" lists each command's flags that apply in one mode only."""
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("- **No flag that does nothing.**") : readme.index("- **A closed pipe.**")]
    text = " ".join(section.split())
    for command, rules in SCOPE.items():
        assert f"{command} --" in text or f"`{command}" in text, command
        for rule in rules:
            for dest in rule.flags:
                assert f"--{dest.replace('_', '-')}" in text, (command, dest)


def test_walks_start_is_checked_in_the_world_a_config_sets(paths):
    """--start 7.9,5.9,0 lies inside paper_sim (--scenario's default) but too near quick's edge
    (8 x 6 m) for the robot's footprint, and quick is the world a --config's scenario: walks in."""
    cfg = Path(paths["d"]) / "quick.yaml"
    cfg.write_text("scenario: quick\n")
    argv = ["walk", "--cmd", "0.5,0,0", "--duration", "1", "--start", "7.9,5.9,0", "--out", paths["out"]]
    _parse(argv)  # in paper_sim
    with pytest.raises(UserError, match="--start"):
        _parse([*argv, "--config", str(cfg)])
