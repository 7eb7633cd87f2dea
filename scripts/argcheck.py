"""The one argument-checking layer of `go2trav`: every command's arguments are checked here,
after parsing and before any work starts.

What a user can rely on (README, "Errors"):

* every number is finite and inside its flag's range (:data:`RANGES`);
* every input file or folder exists and is readable as what it should be (a scenario, a
  model checkpoint, a YAML config, Nav2 primitives, a costmap, shard folders);
* ``--out`` can be created and written, is not an existing file, and is empty, unless
  ``--overwrite`` (the old run moves to ``OUT.prev-<date>-<time>``, nothing is deleted) or
  ``collect --append`` (adds to the folder on purpose); ``stream --overwrite`` keeps
  ``OUT/data``, the recording it reuses when its key matches;
* a bad value is refused with exit status 2 and one line that names the flag and value.

The parser class and help formatter of every command live here too (:class:`CliParser`,
:class:`HelpFormatter`): argparse's own usage errors become one line, and ``--help`` shows
every default.

The ``--out`` and input-file checks live in :mod:`scripts.argcheck_paths`, each command's
cross-flag checks in :mod:`scripts.argcheck_commands`; this module keeps the numeric ranges
and the entry points (:func:`check`, :func:`add_common_arguments`, :func:`prepare_out`) and
re-exports the moved names.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from scripts.argcheck_commands import (  # noqa: F401  (re-exported)
    DEFAULT_SCENARIO,
    EXTRA,
    check_pose,
    check_pose_in_world,
    parse_order,
    parse_seeds,
)
from scripts.argcheck_paths import (  # noqa: F401  (re-exported)
    OUT_IS_FILE,
    OUT_KEEP,
    _fail,
    check_costmap,
    check_model,
    check_out,
    check_primitives,
    check_scenario,
    check_yaml,
)
from scripts.ranges import AT_LEAST_1, FRACTION, LETHAL_TAU, POSITIVE, SEED, TRIALS, WORKERS, Range

__all__ = ["CliParser", "HelpFormatter", "RANGES", "Range", "add_common_arguments", "check", "prepare_out"]


class CliParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")

    def _get_values(self, action: argparse.Action, arg_strings: list[str]):  # type: ignore[override]
        """Refuse an empty value for any flag: ``--costmap ''`` would otherwise read as not given,
        and a ``type=Path`` flag would turn it into the current folder."""
        if action.option_strings and any(not s.strip() for s in arg_strings):
            self.error(f"argument {'/'.join(action.option_strings)}: must not be empty")
        return super()._get_values(action, arg_strings)


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the module docstrings' layout and appends each valued flag's default to its help: not a
    switch's (off), nor a default of None (not given), which the help states in words where it matters."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        if action.nargs == 0 or action.default is None:
            return action.help
        return super()._get_help_string(action)


# ----------------------------------------------------------------------------- ranges


#: command -> flag dest -> range of its value (each element for nargs flags); ``"*"`` applies to all
RANGES: dict[str, dict[str, Range]] = {
    "*": {"seed": SEED},
    "world": {"view_size": Range(16, 4096)},
    "bench": {"repeats": Range(1, 1000)},
    "collect": {"minutes": POSITIVE, "speed": Range(0.0, 1.5, lo_open=True), "views": Range(1, 64)},
    "map": {
        "minutes": POSITIVE,
        "speed": Range(0.0, 1.5, lo_open=True),
        "fusion_lambda": Range(0.0, 10.0),
        "max_range": POSITIVE,
    },
    "trials": {
        "trials": TRIALS,
        "workers": WORKERS,
        "max_time": POSITIVE,
        "start_jitter": Range(0.0, 10.0),
        "lethal_tau": LETHAL_TAU,
    },
    "campaign": {
        "trials": TRIALS,
        "retention_trials": Range(0, 10000),
        "workers": WORKERS,
        "max_time": POSITIVE,
        "start_jitter": Range(0.0, 10.0),
        "lethal_tau": LETHAL_TAU,
    },
    "reproduce": {"workers": WORKERS},
    "benchmark": {
        "worlds": Range(1, 1000),
        "workers": WORKERS,
        "collect_minutes": POSITIVE,
        "views": Range(1, 64),
        "max_epochs": Range(1, 100000),
        "map_minutes": POSITIVE,
        "trials": TRIALS,
        "max_time": POSITIVE,
    },
    "stream": {"anchor_fraction": Range(0.0, 1.0, lo_open=True, hi_open=True), "stream_orders": Range(1, 100)},
    "train": {"max_epochs": Range(1, 100000), "threads": Range(1, 1024)},
    "walk": {
        "duration": POSITIVE,
        "settle": Range(0.0, 600.0),
        "friction": Range(0.0, 5.0, lo_open=True),
        "dt": POSITIVE,
    },
    "plan": {
        "resolution": Range(0.01, 2.0),
        "unfavorable_tau": FRACTION,
        "turning_radius": POSITIVE,
        "time_limit": POSITIVE,
        "cost_inflation": Range(0.0, 5.0),
        "lethal_tau": LETHAL_TAU,
    },
    "rl": {
        "steps": AT_LEAST_1,
        "n_steps": Range(2),
        "batch_size": Range(2),
        "epochs": AT_LEAST_1,
        "start_noise": Range(0.0, 100.0),
        "max_episode_s": POSITIVE,
    },
}


def _flag(action_by_dest: dict[str, argparse.Action], dest: str) -> str:
    a = action_by_dest.get(dest)
    return a.option_strings[-1] if a is not None and a.option_strings else dest


def _numbers(value: Any) -> list:
    if isinstance(value, (list, tuple)):
        return [v for v in value if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else []


def check_numbers(command: str, args: argparse.Namespace, flags: dict[str, argparse.Action]) -> None:
    """Every number finite; every ranged flag within its :data:`RANGES` entry."""
    ranges = {**RANGES["*"], **RANGES.get(command, {})}
    for dest, value in vars(args).items():
        if dest.startswith("_"):
            continue
        for v in _numbers(value):
            if isinstance(v, float) and not math.isfinite(v):
                raise _fail(_flag(flags, dest), value, "must be a finite number")
            r = ranges.get(dest)
            if r is not None and not r.contains(v):
                raise _fail(_flag(flags, dest), value, f"must be {r}")


def check(command: str, args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Run every check on ``args`` of ``command``; raises :class:`scripts.errors.UserError` on the first failure."""
    flags = {a.dest: a for a in parser._actions}
    check_numbers(command, args, flags)
    ns = vars(args)
    if ns.get("scenario") is not None and command not in ("plan",):
        check_scenario(ns["scenario"])
    if ns.get("config") is not None:
        check_yaml("--config", str(ns["config"]))
    if ns.get("model") is not None:
        check_model("--model", str(ns["model"]))
    if command in EXTRA:
        EXTRA[command](args)
    if ns.get("out") is not None:
        # `collect --append` adds to the folder and `campaign --resume` continues in it, on purpose
        check_out(command, str(ns["out"]), bool(ns.get("overwrite")), bool(ns.get("append") or ns.get("resume")))
        _inputs_outside_out(command, args, flags)


def _inputs_outside_out(command: str, args: argparse.Namespace, flags: dict[str, argparse.Action]) -> None:
    """With ``--overwrite``, no input may live inside ``--out`` (it would be moved aside)."""
    if command in OUT_IS_FILE or not getattr(args, "overwrite", False):
        return
    out = Path(args.out).absolute()
    keep = [out / k for k in OUT_KEEP.get(command, ())]
    for dest in ("scenario", "model", "config", "data", "recording", "costmap", "primitives"):
        values = getattr(args, dest, None)
        for v in values if isinstance(values, list) else [values]:
            if v is None or not Path(v).exists():
                continue
            p = Path(v).absolute()
            if (p == out or out in p.parents) and not any(p == k or k in p.parents for k in keep):
                raise _fail(
                    _flag(flags, dest),
                    str(v),
                    f"lies inside --out {args.out}, which --overwrite would move aside; choose another --out",
                )


#: commands that walk the robot: they take ``--controller`` (the tree's ``controller.backend``)
WALKING_COMMANDS: tuple[str, ...] = ("walk", "collect", "map", "trials", "campaign", "stream", "bench", "rl")


def add_common_arguments(command: str, parser: argparse.ArgumentParser) -> None:
    """Flags every command shares: ``--no-progress`` and, for a folder ``--out``, ``--overwrite``;
    ``--controller`` for the :data:`WALKING_COMMANDS`."""
    dests = {a.dest for a in parser._actions}
    if command in WALKING_COMMANDS and "controller" not in dests:
        from envs.go2.controller_config import CONTROLLER_BACKENDS

        parser.add_argument(
            "--controller",
            choices=CONTROLLER_BACKENDS,
            default=CONTROLLER_BACKENDS[0],
            help="trot controller (the tree's controller.backend): reference, whose numbers every report "
            "here comes from, or compiled, the same law compiled with numba, equal to rounding, about 2x "
            "faster per control tick (default: %(default)s)",
        )
    if "no_progress" not in dests:
        parser.add_argument(
            "--no-progress",
            action="store_true",
            help="hide progress bars (this command has none; accepted by every command)",
        )
    if "out" in dests and command not in OUT_IS_FILE:
        parser.add_argument(
            "--overwrite",
            action="store_true",
            help="rerun into a folder that holds files: move them to OUT.prev-<date>-<time> first (default: refuse)",
        )
    elif "out" in dests:
        parser.add_argument(
            "--overwrite",
            action="store_true",
            help="replace an existing --out file: move it to OUT.prev-<date>-<time>.json first (default: refuse)",
        )


def _move_file_aside(command: str, out: Path) -> Path | None:
    """An existing ``--out`` file goes to ``OUT.prev-<date>-<time><suffix>``; returns where, or None."""
    if not out.is_file():
        return None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    previous, k = out.with_name(f"{out.stem}.prev-{stamp}{out.suffix}"), 1
    while previous.exists():
        k += 1
        previous = out.with_name(f"{out.stem}.prev-{stamp}-{k}{out.suffix}")
    out.rename(previous)
    print(f"go2trav {command}: --out {out} held an earlier result: moved to {previous}", flush=True)
    return previous


def prepare_out(command: str, args: argparse.Namespace) -> Path | None:
    """After :func:`check`: with ``--overwrite``, move what ``--out`` holds to
    ``OUT.prev-<date>-<time>`` (except :data:`OUT_KEEP`); returns that folder, or ``None``."""
    if not getattr(args, "overwrite", False) or getattr(args, "append", False):
        return None
    out = Path(args.out).resolve()
    if command in OUT_IS_FILE:
        return _move_file_aside(command, out)
    keep = set(OUT_KEEP.get(command, ()))
    entries = [p for p in out.iterdir() if p.name not in keep] if out.is_dir() else []
    if not entries:
        return None
    previous = out.with_name(f"{out.name}.prev-{time.strftime('%Y%m%d-%H%M%S')}")
    k = 1
    while previous.exists():
        k += 1
        previous = out.with_name(f"{out.name}.prev-{time.strftime('%Y%m%d-%H%M%S')}-{k}")
    if not keep:
        out.rename(previous)
    else:
        previous.mkdir()
        for p in entries:
            p.rename(previous / p.name)
    print(f"go2trav {command}: --out {out} held an earlier run: moved to {previous}", flush=True)
    return previous
