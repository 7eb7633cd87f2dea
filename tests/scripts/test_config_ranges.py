"""The experiment tree's numbers (scripts.config_ranges) and its sections' own checks: a --config
YAML cannot set what the flags refuse, and a bad value is one line naming its key, not a crash
in the middle of a run."""

from __future__ import annotations

import importlib
import math

import pytest

from common.config import config_to_dict
from scripts.argcheck import RANGES
from scripts.cli import COMMANDS
from scripts.config import ExperimentConfig, build_experiment
from scripts.config_ranges import TREE_RANGES, _numbers
from scripts.errors import UserError

DEFAULTS = {k: v for k, v in config_to_dict(ExperimentConfig()).items() if k != "args"}
NUMBERS = dict(_numbers(DEFAULTS))  # dotted key -> a default number (the last element of a sequence)


def _tree(dotted: str, value) -> dict:
    tree: dict = {}
    d = tree
    *head, last = dotted.split(".")
    for h in head:
        d = d.setdefault(h, {})
    d[last] = value
    return tree


def _leaf_default(dotted: str):
    d = DEFAULTS
    for part in dotted.split("."):
        d = d[part]
    return d


def test_every_range_names_a_number_of_the_tree():
    assert set(TREE_RANGES) <= set(NUMBERS)
    build_experiment({})  # the defaults pass


@pytest.mark.parametrize("key", sorted(k for k, v in NUMBERS.items() if isinstance(v, float)))
def test_no_float_key_takes_nan_or_inf(key):
    seq = isinstance(_leaf_default(key), (list, tuple))
    for bad in (math.nan, math.inf):  # refused here or by the section's own check, naming the key
        with pytest.raises(UserError, match=key.split(".")[-1]):
            build_experiment(_tree(key, [bad] if seq else bad))


@pytest.mark.parametrize("key", sorted(NUMBERS))
def test_no_key_is_signed(key):
    seq = isinstance(_leaf_default(key), (list, tuple))
    with pytest.raises(UserError, match=key.split(".")[-1]):
        build_experiment(_tree(key, [-1] if seq else -1))


def test_a_key_a_flag_sets_has_the_flags_range():
    """Every flag bound to a tree key with a range in argcheck.RANGES: the key has the same range."""
    pairs = 0
    for command, (module_name, _) in COMMANDS.items():
        bindings = getattr(importlib.import_module(module_name), "CONFIG_BINDINGS", {})
        ranges = {**RANGES["*"], **RANGES.get(command, {})}
        for dest, (keys, _) in bindings.items():
            if dest in ranges:
                for key in (keys,) if isinstance(keys, str) else keys:
                    assert TREE_RANGES.get(key) == ranges[dest], (command, dest, key)
                    pairs += 1
    assert pairs >= 10


@pytest.mark.parametrize(
    "tree, needle",
    [
        ({"map": {"size_m": 1e308}}, "size_m"),  # was an OverflowError from the cell count
        ({"campaign": {"seeds": []}}, "seeds"),  # was an IndexError after OUT was created
        ({"campaign": {"methods": []}}, "methods"),
        ({"trials": {"methods": ["oracle", "oracle"]}}, "methods"),
        ({"trials": {"backend": "nosuch"}}, "backend"),  # was accepted, and unused with one worker
        ({"navigator": {"motion_model": "nosuch"}}, "motion_model"),  # was a crash when a trial started
        ({"navigator": {"num_headings": 5}}, "num_headings"),
        ({"trials": {"max_time_s": -1.0}}, "trials.max_time_s"),  # refused as --max-time, accepted here
        ({"campaign": {"trials": 0}}, "campaign.trials"),
    ],
)
def test_a_bad_section_value_names_its_key(tree, needle):
    with pytest.raises(UserError, match=needle):
        build_experiment(tree)
