"""Per-command checks of :mod:`scripts.argcheck`: the cross-flag rules of each command (:data:`EXTRA`),
run after the generic checks, with the pose and seed parsers they use.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable

from scripts.argcheck_paths import _fail, _input_path, check_costmap, check_primitives, check_scenario
from scripts.errors import UserError


def check_pose(flag: str, value: str) -> tuple[float, float, float]:
    try:
        parts = [float(v) for v in value.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 3 or not all(math.isfinite(v) for v in parts):
        raise _fail(flag, value, "must be x,y,yaw (three finite numbers)")
    return parts[0], parts[1], parts[2]


def check_pose_in_world(flag: str, value: str, scenario) -> None:
    from envs.world.scenario import footprint_problem

    problem = footprint_problem(check_pose(flag, value), scenario.size, tuple(w.rect for w in scenario.walls))
    if problem:
        raise _fail(flag, value, f"{problem} of scenario {scenario.name!r}")


# ----------------------------------------------------------------------------- per command


def _walk(args: argparse.Namespace) -> None:
    if args.cmd:
        try:
            cmd = [float(v) for v in args.cmd.split(",")]
        except ValueError:
            cmd = []
        if len(cmd) != 3 or not all(math.isfinite(v) for v in cmd):
            raise _fail("--cmd", args.cmd, "must be vx,vy,wz (three finite numbers)")
    if args.start:
        x, y, _ = check_pose("--start", args.start)
        if args.friction is not None and max(abs(x), abs(y)) > 35.0:
            raise _fail("--start", args.start, "lies off the 80 x 80 m flat plane (|x|, |y| <= 35 m)")
        # in a scenario: checked against the tree's world (a --config may set it), scripts.argcheck_scope


def _plan(args: argparse.Namespace) -> None:
    if bool(args.oracle) == bool(args.costmap):
        raise UserError("give exactly one of --oracle (with --scenario) or --costmap MAP.npz")
    scenario = check_scenario(args.scenario) if args.scenario else None
    for flag, value in (("--start", args.start), ("--goal", args.goal)):
        if value:
            if scenario is not None and args.oracle:
                check_pose_in_world(flag, value, scenario)
            else:
                check_pose(flag, value)
    if args.primitives:
        check_primitives("--primitives", args.primitives)
    if args.costmap:
        check_costmap("--costmap", args.costmap)


def parse_seeds(text) -> tuple[int, ...]:
    """``'0-2'`` -> (0, 1, 2); ``'3,5'`` -> (3, 5); a list passes through. Raises UserError naming --seeds."""
    if isinstance(text, (list, tuple)):
        return tuple(int(s) for s in text)
    t = str(text).strip()
    try:
        if "-" in t.lstrip("-") and "," not in t:
            a, b = (int(v) for v in t.split("-", 1))
            if b < a:
                raise UserError(f"--seeds {text!r}: the range ends before it starts ({b} < {a})")
            seeds = tuple(range(a, b + 1))
        else:
            seeds = tuple(int(v) for v in t.split(",") if v.strip())
    except ValueError:
        raise UserError(f"--seeds {text!r}: give 'A-B' or 'A,B,C' (integers >= 0)") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise UserError(f"--seeds {text!r}: give distinct integers >= 0, 'A-B' or 'A,B,C'")
    return seeds


def parse_methods(text) -> tuple[str, ...]:
    """``trials``/``campaign --methods``: ``'offline,clp'`` -> ``('offline', 'clp')``; a sequence
    passes through. Raises UserError naming --methods for an unknown, repeated or missing method."""
    from scripts.closed_loop_methods import methods_problem

    names = tuple(m.strip() for m in text.split(",") if m.strip()) if isinstance(text, str) else tuple(text)
    problem = methods_problem(names)
    if problem is not None:
        raise _fail("--methods", text, problem)
    return names


def parse_order(text: str | None) -> list[str] | None:
    """``stream --order``: ``'grass,ice'`` -> ``['grass', 'ice']``, None when not given. Raises
    UserError naming --order for a list that names no surface or one twice."""
    if text is None:
        return None
    names = [s.strip() for s in text.split(",") if s.strip()]
    if not names:
        raise _fail("--order", text, "names no surface")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise _fail("--order", text, f"names {', '.join(twice)} more than once")
    return names


def _trials(args: argparse.Namespace) -> None:  # --model, where the methods need it: scripts.argcheck_scope
    parse_methods(args.methods)


def _campaign(args: argparse.Namespace) -> None:
    _trials(args)
    parse_seeds(args.seeds)
    if args.resume and args.overwrite:  # here, before --overwrite moves the folder aside
        raise UserError("--resume continues the campaign in --out; --overwrite would move it aside: give one")
    # the retention scenario, the flag's or a --config's: scripts.argcheck_scope


def stream_scenario(args: argparse.Namespace) -> str:
    """``stream``'s scenario: ``--scenario``; without it, the one ``DATA/recording.json`` names
    (``--data`` from an earlier recording), else :data:`DEFAULT_STREAM_SCENARIO`. A ``--scenario``
    that the recording contradicts is refused: the report would name the wrong world."""
    import json
    from pathlib import Path

    recorded = None
    record = Path(args.data) / "recording.json" if args.data is not None else None
    if record is not None and record.is_file():
        try:
            recorded = json.loads(record.read_text(encoding="utf-8")).get("scenario")
        except (OSError, ValueError, AttributeError) as exc:
            raise _fail("--data", str(args.data), f"unreadable {record.name} ({exc})") from None
    if args.scenario is None:
        return recorded or DEFAULT_STREAM_SCENARIO
    if recorded is not None and check_scenario(args.scenario).name != recorded:
        raise _fail("--scenario", args.scenario, f"--data {args.data} was recorded in {recorded!r}")
    return args.scenario


def _stream(args: argparse.Namespace) -> None:
    parse_seeds(args.seeds)
    for flag, value in (("--data", args.data), ("--recording", args.recording)):
        if value is not None:
            _input_path(flag, value, "folder")
    parse_order(args.order)  # where --order applies: scripts.argcheck_scope
    stream_scenario(args)


def _rl(args: argparse.Namespace) -> None:
    if args.n_steps is not None and args.n_steps > args.steps:
        raise _fail("--n-steps", args.n_steps, f"must be <= --steps ({args.steps}): one rollout, longer than the run")


def _train(args: argparse.Namespace) -> None:
    for d in args.data:
        _input_path("--data", d, "folder")


def _map(args: argparse.Namespace) -> None:
    from scripts.errors import parse_weights_arg

    parse_weights_arg(args.weights)


def _benchmark(args: argparse.Namespace) -> None:
    if args.weights is not None:
        _map(args)


#: command -> cross-flag checks run after the generic ones
EXTRA: dict[str, Callable[[argparse.Namespace], None]] = {
    "walk": _walk,
    "plan": _plan,
    "trials": _trials,
    "campaign": _campaign,
    "stream": _stream,
    "train": _train,
    "map": _map,
    "benchmark": _benchmark,
    "rl": _rl,
}

#: the scenario every command uses when none is given
DEFAULT_SCENARIO = "paper_sim"
#: ``stream``'s, the continual-learning world (README, ``go2trav stream``)
DEFAULT_STREAM_SCENARIO = "stream"
