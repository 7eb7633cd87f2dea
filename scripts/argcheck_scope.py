"""The checks that need the resolved mode of a run: flags given where they do nothing (refused,
not silently ignored), and what the mode needs (README, "Errors").

A flag often applies to one mode of its command only: ``plan --time-limit`` to the sampling
planners, ``trials --model`` to the learned methods, ``stream --anchor-fraction`` to a ``--data``
folder without ``DATA/anchor``. Given in another mode, the command would run and succeed
without it, and the user would read results they did not ask for. :func:`check_scope` refuses
such a flag with one line that names it and says where it applies (:data:`SCOPE`). It also
refuses a mode that lacks what it needs (:data:`NEEDED`: the learned methods' ``--model``, a
retention scenario that loads, a ``walk --start`` inside the world walked), judged on the
resolved tree, where a ``--config`` may have set the methods or the world.

Only flags given on the command line count (``explicit``): the ``args:`` of a run's
``config.yaml`` hold every flag, defaults included, and a rerun takes them as defaults. The
check runs after the experiment tree is resolved, so a mode that a ``--config`` sets (the
methods of ``trials.methods``, ``campaign.retention_scenario``) is the mode the run will have.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from scripts.closed_loop_methods import CONTINUAL, LEARNED, TRAIN_RUN_FILES
from scripts.errors import UserError

__all__ = ["NEEDED", "SCOPE", "ScopeRule", "check_scope"]

SAMPLING_PLANNERS = "bitstar, rrtstar, aorrtc"


@dataclass(frozen=True)
class ScopeRule:
    """``flags`` (dests) do nothing when ``unread(args, tree)`` returns a reason; None when they apply."""

    flags: tuple[str, ...]
    unread: Callable[[argparse.Namespace, Any], str | None]


def _lattice_with_file(args: argparse.Namespace, tree: Any) -> str | None:
    if args.planner == "lattice" and args.primitives:
        return "applies to generated primitives; the Nav2 file --primitives defines the lattice"
    return None


def _no_learned_method(methods: Any) -> str | None:
    if not any(m in LEARNED for m in methods):
        return f"applies to the learned methods ({', '.join(LEARNED)}); the methods {','.join(methods)} have none"
    return None


def _model_needed(methods: Any, model: Any) -> str | None:
    learned = [m for m in methods if m in LEARNED]
    if learned and not model:
        return (
            f"--model is required: the methods {','.join(methods)} include learned methods "
            f"({', '.join(learned)}), which need a model.pt of `go2trav train`"
        )
    continual = [m for m in methods if m in CONTINUAL]
    missing = [n for n in TRAIN_RUN_FILES if model and not (Path(model).parent / n).is_file()]
    if continual and missing:
        return (
            f"--model {model}: its folder holds no {missing[0]}; {', '.join(continual)} need the whole "
            "folder `go2trav train` wrote (an interrupted train, or a model.pt copied out?)"
        )
    return None


def _stream_split(args: argparse.Namespace, tree: Any) -> str | None:
    if args.data is not None or args.synthetic:
        source = "--data" if args.data is not None else "--synthetic"
        return f"applies to --recording and to the stream recorded in --scenario; {source} comes split and ordered"
    return None


def _anchor_fraction(args: argparse.Namespace, tree: Any) -> str | None:
    if args.data is None:
        return "applies to --data without an anchor folder; the other sources bring DATA/anchor"
    if (Path(args.data) / "anchor").is_dir():
        return f"applies to --data without an anchor folder; {Path(args.data) / 'anchor'} exists"
    return None


def _bench_controller(args: argparse.Namespace, tree: Any) -> str | None:
    from scripts.bench import CONTROLLER_COMPONENTS, component_names  # registered with the command

    try:
        names = component_names(args.component)
    except UserError:
        return None  # an unknown component: the command names it
    if not set(names) & set(CONTROLLER_COMPONENTS):
        return f"applies to the components {', '.join(CONTROLLER_COMPONENTS)} (locomotion walks both controllers)"
    return None


#: command -> the rules of its flags that apply in one mode only
SCOPE: dict[str, tuple[ScopeRule, ...]] = {
    "plan": (
        ScopeRule(
            ("resolution", "unfavorable_tau"),
            lambda a, t: "applies to --oracle; a --costmap brings its own cells and tau" if a.costmap else None,
        ),
        ScopeRule(
            ("time_limit",),
            lambda a, t: (
                f"applies to the sampling planners ({SAMPLING_PLANNERS}); the lattice's limit is "
                "max_planning_time_s in the lattice: section of --config"
                if a.planner == "lattice"
                else None
            ),
        ),
        ScopeRule(("motion_model", "turning_radius", "headings"), _lattice_with_file),
        ScopeRule(
            ("primitives", "headings"),
            lambda a, t: "applies to --planner lattice" if a.planner != "lattice" else None,
        ),
    ),
    # naive plans on tau = 1 and oracle on the ground truth: no learned map to fuse or weight
    "trials": (ScopeRule(("model", "weights", "fusion"), lambda a, t: _no_learned_method(t.trials.methods)),),
    "campaign": (
        ScopeRule(("model", "weights", "fusion"), lambda a, t: _no_learned_method(t.campaign.methods)),
        ScopeRule(
            ("retention_trials",),
            lambda a, t: "applies with --retention-scenario" if t.campaign.retention_scenario is None else None,
        ),
    ),
    "walk": (
        ScopeRule(
            ("seed",),
            lambda a, t: (
                "applies to --random-commands and the foot-force sensor's noise; --cmd with "
                "--no-foot-sensor draws nothing"
                if not a.random_commands and a.no_foot_sensor
                else None
            ),
        ),
    ),
    "bench": (ScopeRule(("controller",), _bench_controller),),
    "rl": (
        ScopeRule(
            ("model",), lambda a, t: "applies to --env Go2TerrainMap-v0" if a.env != "Go2TerrainMap-v0" else None
        ),
    ),
    "stream": (
        ScopeRule(("order", "initial_surface"), _stream_split),
        ScopeRule(("anchor_fraction",), _anchor_fraction),
    ),
}


def _campaign_needs(args: argparse.Namespace, tree: Any) -> str | None:
    from scripts.argcheck_paths import check_scenario

    reason = _model_needed(tree.campaign.methods, tree.trials.model)
    if reason is None and tree.campaign.retention_scenario is not None:  # read after the campaign's trials
        try:
            check_scenario(tree.campaign.retention_scenario)
        except UserError as exc:
            return f"--retention-scenario {tree.campaign.retention_scenario!r} (campaign.retention_scenario): {exc}"
    return reason


def _walk_start_in_world(args: argparse.Namespace, tree: Any) -> str | None:
    from scripts.argcheck_commands import check_pose_in_world
    from scripts.argcheck_paths import check_scenario

    if args.start and args.friction is None:  # the world walked: --scenario, or a --config's scenario:
        try:
            check_pose_in_world("--start", args.start, check_scenario(tree.scenario))
        except UserError as exc:
            return str(exc)
    return None


#: command -> what its resolved mode needs: a reason to refuse, or None (the tree's methods,
#: model, retention scenario and world, which a --config may set as well as the flags)
NEEDED: dict[str, Callable[[argparse.Namespace, Any], str | None]] = {
    "trials": lambda a, t: _model_needed(t.trials.methods, t.trials.model),
    "campaign": _campaign_needs,
    "walk": _walk_start_in_world,
}


def check_scope(
    command: str, args: argparse.Namespace, explicit: set[str], tree: Any, parser: argparse.ArgumentParser
) -> None:
    """Raise :class:`UserError` for what the resolved mode of ``command`` needs and lacks
    (:data:`NEEDED`), then for the first flag in ``explicit`` that the mode does not read."""
    need = NEEDED.get(command)
    reason = need(args, tree) if need is not None else None
    if reason is not None:
        raise UserError(reason)
    flags: dict[str, str] = {}  # dest -> its flags ("--fusion/--paper" share one dest)
    for a in parser._actions:
        if a.option_strings:
            flags[a.dest] = f"{flags[a.dest]}/{a.option_strings[-1]}" if a.dest in flags else a.option_strings[-1]
    for rule in SCOPE.get(command, ()):
        given = [d for d in rule.flags if d in explicit]
        if not given:
            continue
        reason = rule.unread(args, tree)
        if reason is not None:
            raise UserError(f"{flags[given[0]]} {reason}")
