"""The numbers of the experiment tree (:class:`scripts.config.ExperimentConfig`), checked when a
tree is built from a ``--config`` YAML or from flags (README, "Errors").

* Every number of the tree is finite: no key takes ``.nan`` or ``.inf``.
* No key of the tree is signed (gains, tolerances, lengths, durations, rates, counts, seeds):
  every number is ``>= 0``.
* The keys of :data:`TREE_RANGES` lie in their range. A key that a flag sets carries that flag's
  range (:data:`scripts.argcheck.RANGES`), so a value refused on the command line is refused in
  a YAML too (``tests/scripts/test_config_ranges.py`` checks every such pair).

A package's own rules (``map.ema_alpha`` in (0, 1], ``controller.body_height_m``, ...) stay in
its dataclass's ``__post_init__``; these are the ones that hold across the tree.
"""

from __future__ import annotations

import math
from typing import Any, Iterator

from scripts.ranges import AT_LEAST_1, LETHAL_TAU, POSITIVE, SEED, TRIALS, WORKERS, Range

__all__ = ["TREE_RANGES", "tree_number_problem"]

#: dotted key -> range of its value (of each element, for a sequence)
TREE_RANGES: dict[str, Range] = {
    "seed": SEED,
    # the map: at most a kilometre square (its grid is allocated), cells of 1 cm to 2 m
    "map.size_m": Range(0.0, 1000.0, lo_open=True),
    "map.resolution_m": Range(0.01, 2.0),
    "map.fusion_lambda": Range(0.0, 10.0),
    "costmap.lethal_tau": LETHAL_TAU,
    "costmap.cost_inflation_m": Range(0.0, 5.0),
    "navigator.replan_hz": POSITIVE,
    "navigator.planner.max_planning_time_s": POSITIVE,
    "continual.seed": SEED,
    "continual.lr": POSITIVE,
    "continual.max_steps": AT_LEAST_1,
    "continual.batch_size": AT_LEAST_1,
    "continual.calibration_k": AT_LEAST_1,
    "continual.lr_grid": POSITIVE,
    "continual.informative_shift_std": POSITIVE,
    "trials.trials": TRIALS,
    "trials.workers": WORKERS,
    "trials.max_time_s": POSITIVE,
    "trials.start_jitter_m": Range(0.0, 10.0),
    "trials.start_jitter_rad": Range(0.0, 10.0),
    "trials.command_hz": POSITIVE,
    "trials.record_path_every_s": POSITIVE,
    "trials.association_views": Range(1, 64),
    "campaign.trials": TRIALS,
    "campaign.seeds": SEED,
    "campaign.retention_trials": Range(0, 10000),
    "controller.control_every": AT_LEAST_1,
    "controller.qp_every": AT_LEAST_1,
}


def _numbers(tree: Any, prefix: str = "") -> Iterator[tuple[str, float]]:
    """(dotted key, number) of every number in ``tree`` (a nested mapping), sequences' elements included."""
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _numbers(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(tree, (list, tuple)):
        for v in tree:
            yield from _numbers(v, prefix)
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool):
        yield prefix, tree


def nonfinite_number(tree: dict) -> tuple[str, float] | None:
    """The first (key, value) of ``tree`` that is NaN or infinite; None when there is none. The
    one rule for every ``--config`` file, also those ``plan``, ``stream`` and ``train`` read as
    their own sections (:func:`scripts.cli.parse_checked`)."""
    for key, v in _numbers(tree):
        if isinstance(v, float) and not math.isfinite(v):
            return key, v
    return None


def tree_number_problem(tree: dict) -> tuple[str, float, str] | None:
    """The first (key, value, what it must be) of ``tree`` (``config_to_dict`` of the tree, the
    ``args`` section left out) that breaks a rule above; None when every number is fine."""
    bad = nonfinite_number(tree)
    if bad is not None:
        return *bad, "must be a finite number"
    for key, v in _numbers(tree):
        r = TREE_RANGES.get(key)
        if r is not None and not r.contains(v):
            return key, v, f"must be {r}"
        if v < 0:
            return key, v, "must be >= 0 (no key of the tree is signed)"
    return None
