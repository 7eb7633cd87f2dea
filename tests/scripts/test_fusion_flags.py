"""`--fusion` / `--paper` on map and trials: the same modes as the map, and they set the tree's map.temporal."""

from __future__ import annotations

import pytest

from traversability.mapping.gridmap import TEMPORAL_MODES, GridMapConfig


def test_the_fusion_flag_offers_the_map_modes_with_the_same_default():
    from scripts.map_cmd import DEFAULT_FUSION, FUSION_CHOICES

    assert FUSION_CHOICES == TEMPORAL_MODES and DEFAULT_FUSION == GridMapConfig().temporal


@pytest.mark.parametrize("command", ["map", "trials"])
def test_fusion_and_paper_flags_set_the_tree(command):
    from scripts import config as xc
    from scripts.cli import build_parser
    from scripts.map_cmd import CONFIG_BINDINGS as MAP_BINDINGS
    from scripts.trials import CONFIG_BINDINGS as TRIALS_BINDINGS

    bindings = {"map": MAP_BINDINGS, "trials": TRIALS_BINDINGS}[command]
    extra = ["--model", "m.pt", "--minutes", "1"] if command == "map" else []
    parser = build_parser(command)
    sub = parser._subparsers._group_actions[0].choices[command]
    # the default is the benchmark's choice, variance (README "Fusion"); --paper is the paper's EMA
    for flags, want in ((["--fusion", "distance"], "distance"), (["--paper"], "ema"), ([], "variance")):
        argv = [*extra, *flags, "--out", "x"]
        args = parser.parse_args([command, *argv])
        exp = xc.resolve(args, bindings, xc.explicit_dests(sub, argv), {})
        assert exp.map.temporal == want
    file_tree = {"map": {"temporal": "distance"}}  # the experiment YAML sets it too
    args = parser.parse_args([command, *extra, "--out", "x"])
    assert xc.resolve(args, bindings, set(), file_tree).map.temporal == "distance"
