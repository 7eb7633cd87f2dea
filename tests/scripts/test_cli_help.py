"""The CLI explains itself: `go2trav` alone lists the commands, every flag has help, and --help
shows the defaults; every command takes --no-progress and (with a folder --out) --overwrite."""

from __future__ import annotations

import argparse

import pytest

from scripts import argcheck
from scripts.cli import COMMANDS, build_parser, main


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def test_go2trav_alone_lists_every_command_on_one_line_each(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out.splitlines()
    for name in COMMANDS:
        rows = [line for line in out if line.split()[:1] == [name]]
        assert len(rows) == 1 and len(rows[0].split()) > 2, name


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_every_flag_has_help_and_every_default_is_shown(command, capsys):
    sp = _subparsers()[command]
    for action in sp._actions:
        assert action.help and action.help != argparse.SUPPRESS, f"{command} {action.option_strings or action.dest}"
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for action in sp._actions:
        valued = action.nargs != 0  # a switch (--quick, --paper) is off unless given
        if action.option_strings and valued and action.default not in (None, argparse.SUPPRESS):
            assert f"(default: {action.default})" in text, f"{command} {action.option_strings}"
    assert "(default: None)" not in text and "(default: False)" not in text
    formatter = sp._get_formatter()
    for action in sp._actions:  # each flag states its default once: in words or appended, not both
        shown = formatter._expand_help(action) if action.help else ""
        assert shown.lower().count("(default") <= 1, f"{command} {action.option_strings}: {shown}"
    assert "--no-progress" in text
    if command not in argcheck.OUT_IS_FILE:
        assert "--overwrite" in text


def test_ranges_name_real_flags():
    dests = {c: {a.dest for a in sp._actions} for c, sp in _subparsers().items()}
    for command, ranges in argcheck.RANGES.items():
        if command != "*":
            assert set(ranges) <= dests[command], command


def test_one_default_scenario():
    defaults = {
        c: next(a.default for a in sp._actions if a.dest == "scenario")
        for c, sp in _subparsers().items()
        if any(a.dest == "scenario" for a in sp._actions)
    }
    defaults.pop("plan")  # --scenario is optional there; --oracle without it uses the default
    defaults.pop("stream")  # the continual-learning world (see README)
    defaults.pop("campaign")  # novel_sim: terrain the offline model never saw (see README)
    assert set(defaults.values()) == {argcheck.DEFAULT_SCENARIO}, defaults


def test_plan_and_trials_share_costmap_defaults():
    from planning.costmap import CostmapConfig
    from scripts.closed_loop import TrialSpec

    sp = _subparsers()
    plan = {a.dest: a.default for a in sp["plan"]._actions}
    trials = {a.dest: a.default for a in sp["trials"]._actions}
    costmap = TrialSpec("oracle").experiment.costmap  # what a trial plans on
    assert plan["cost_inflation"] == costmap.cost_inflation_m > 0
    assert plan["lethal_tau"] == trials["lethal_tau"] == costmap.lethal_tau == CostmapConfig().lethal_tau
