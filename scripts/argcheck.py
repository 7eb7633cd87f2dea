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
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from scripts.errors import UserError

__all__ = ["CliParser", "HelpFormatter", "RANGES", "Range", "add_common_arguments", "check", "prepare_out"]


class CliParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")


class HelpFormatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the module docstrings' layout and appends each flag's default to its help."""


# ----------------------------------------------------------------------------- ranges


@dataclass(frozen=True)
class Range:
    """``lo <= v <= hi`` (``<`` where open); ``None`` leaves that side unbounded."""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, v: float) -> bool:
        if self.lo is not None and (v <= self.lo if self.lo_open else v < self.lo):
            return False
        return not (self.hi is not None and (v >= self.hi if self.hi_open else v > self.hi))

    def __str__(self) -> str:
        def fmt(v: float) -> str:
            return str(v) if isinstance(v, int) else f"{v:g}"

        if self.hi is None:
            return f"{'>' if self.lo_open else '>='} {fmt(self.lo)}"
        if self.lo is None:
            return f"{'<' if self.hi_open else '<='} {fmt(self.hi)}"
        return f"in {'(' if self.lo_open else '['}{fmt(self.lo)}, {fmt(self.hi)}{')' if self.hi_open else ']'}"


POSITIVE = Range(0.0, lo_open=True)
AT_LEAST_1 = Range(1)
FRACTION = Range(0.0, 1.0)
SEED = Range(0, 2**32 - 1)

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
        "trials": Range(1, 10000),
        "workers": Range(1, 256),
        "max_time": POSITIVE,
        "start_jitter": Range(0.0, 10.0),
        "lethal_tau": Range(0.0, 1.0, hi_open=True),
    },
    "campaign": {
        "trials": Range(1, 10000),
        "retention_trials": Range(0, 10000),
        "workers": Range(1, 256),
        "max_time": POSITIVE,
        "start_jitter": Range(0.0, 10.0),
        "lethal_tau": Range(0.0, 1.0, hi_open=True),
    },
    "reproduce": {"workers": Range(1, 256)},
    "benchmark": {
        "worlds": Range(1, 1000),
        "workers": Range(1, 256),
        "collect_minutes": POSITIVE,
        "views": Range(1, 64),
        "max_epochs": Range(1, 100000),
        "map_minutes": POSITIVE,
        "trials": Range(1, 10000),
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
        "lethal_tau": Range(0.0, 1.0, hi_open=True),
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

#: commands whose ``--out`` is one file, not a folder
OUT_IS_FILE = {"bench"}
#: command -> entries of ``--out`` that ``--overwrite`` leaves in place (reused inputs)
OUT_KEEP = {"stream": ("data",)}


def _flag(action_by_dest: dict[str, argparse.Action], dest: str) -> str:
    a = action_by_dest.get(dest)
    return a.option_strings[-1] if a is not None and a.option_strings else dest


def _fail(flag: str, value: Any, why: str) -> UserError:
    shown = repr(value) if isinstance(value, str) else str(value)
    return UserError(f"{flag} {shown}: {why}")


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


# ----------------------------------------------------------------------------- files


def _existing_ancestor(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def _probe_writable(flag: str, value: str, folder: Path) -> None:
    """Create and delete a temporary file in ``folder`` (catches read-only file systems too)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=".go2trav-probe-", dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise _fail(flag, value, f"cannot write in {folder} ({exc.strerror or exc})") from None


def check_out(command: str, value: str, overwrite: bool, append: bool) -> None:
    """``--out`` can be written: a folder (a file for :data:`OUT_IS_FILE`) that is not an existing
    file, whose nearest existing ancestor is a writable folder, and that is empty unless
    ``overwrite`` or ``append``."""
    p = Path(value)
    if command in OUT_IS_FILE:
        if p.is_dir():
            raise _fail("--out", value, "is a folder; give the JSON file to write")
    elif p.exists() and not p.is_dir():
        raise _fail("--out", value, "is an existing file; give a folder")
    anc = _existing_ancestor(p if command not in OUT_IS_FILE else p.parent)
    if not anc.is_dir():
        raise _fail("--out", value, f"{anc} is a file, so the folder cannot be created")
    _probe_writable("--out", value, anc)
    if command not in OUT_IS_FILE and p.is_dir() and not (overwrite or append):
        n = sum(1 for _ in p.iterdir())
        shards = len(list(p.glob("shard_*.npz"))) if command == "collect" else 0
        what = f"{shards} shards of an earlier collect" if shards else f"{n} entries of an earlier run"
        also = ", --append to add to them" if shards else ""
        if n:
            raise _fail(
                "--out",
                value,
                f"already holds {what}; give a new folder{also}, or --overwrite to move "
                "the old run to OUT.prev-<date>-<time>",
            )


def _input_path(flag: str, value: Any, kind: str = "file") -> Path:
    p = Path(value)
    ok = p.is_file() if kind == "file" else p.is_dir()
    if not ok:
        raise _fail(
            flag, str(value), f"no such {kind}" + (" (it is a folder)" if kind == "file" and p.is_dir() else "")
        )
    if not os.access(p, os.R_OK):
        raise _fail(flag, str(value), "is not readable")
    return p


def check_model(flag: str, value: str) -> None:
    """A regressor checkpoint that loads and predicts finite values."""
    import numpy as np

    from traversability.learning.regressor import TraversabilityModel

    _input_path(flag, value)
    try:
        model = TraversabilityModel.load(value)
        pred = model.predict(np.zeros((2, model.config.input_dim), dtype=np.float32))
    except (ValueError, TypeError, KeyError, RuntimeError) as exc:
        raise _fail(flag, value, f"not a usable model checkpoint ({' '.join(str(exc).split())[:200]})") from None
    if not all(np.all(np.isfinite(np.asarray(getattr(pred, f)))) for f in ("mean",)):
        raise _fail(flag, value, "the model predicts non-finite values")
    from traversability.perception.features import TextureBackboneConfig

    want, cfg = TextureBackboneConfig().descriptor_dim, model.config  # the backbone map / trials / stream run
    if cfg.descriptor_dim != want:
        plus = " plus the view distance" if cfg.distance_input else ""
        raise _fail(flag, value, f"takes {cfg.descriptor_dim}-d descriptors{plus}; the texture backbone gives {want}")


def check_yaml(flag: str, value: str) -> None:
    """A UTF-8 YAML file holding a mapping (or nothing)."""
    import yaml

    p = _input_path(flag, value)
    try:
        data = yaml.safe_load(p.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise _fail(flag, value, f"is not UTF-8 text (byte offset {exc.start})") from None
    except yaml.YAMLError as exc:
        raise _fail(flag, value, f"is not valid YAML ({' '.join(str(exc).split())[:160]})") from None
    if data is not None and not isinstance(data, dict):
        raise _fail(flag, value, f"must hold a mapping of sections, got {type(data).__name__}")


def check_scenario(value: str):
    from scripts.errors import load_scenario_arg

    return load_scenario_arg(value)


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


def check_primitives(flag: str, value: str) -> None:
    from planning.primitives import load_nav2_primitives

    _input_path(flag, value)
    try:
        load_nav2_primitives(value)
    except (ValueError, KeyError, TypeError, OSError) as exc:
        raise _fail(flag, value, f"not a Nav2 lattice primitives file ({' '.join(str(exc).split())[:160]})") from None


def check_costmap(flag: str, value: str) -> None:
    import zipfile

    import numpy as np

    _input_path(flag, value)
    try:
        with np.load(value, allow_pickle=False) as z:
            missing = [k for k in ("tau", "origin_xy", "resolution_m") if k not in z.files]
            tau = z["tau"] if not missing else None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise _fail(flag, value, f"not a readable npz file ({exc})") from None
    if missing:
        raise _fail(flag, value, f"lacks {missing}")
    if tau.ndim != 2 or tau.size == 0:
        raise _fail(flag, value, f"tau must be a non-empty 2-D grid, got shape {tau.shape}")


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
        if args.friction is not None:
            x, y, _ = check_pose("--start", args.start)
            if max(abs(x), abs(y)) > 35.0:
                raise _fail("--start", args.start, "lies off the 80 x 80 m flat plane (|x|, |y| <= 35 m)")
        else:
            check_pose_in_world("--start", args.start, check_scenario(args.scenario or DEFAULT_SCENARIO))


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


def _trials(args: argparse.Namespace) -> None:
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if any(m in ("offline", "clp", "replay") for m in methods) and not args.model:
        raise UserError(
            f"--model is required: --methods {args.methods!r} includes learned methods, which need "
            "a model.pt of `go2trav train`"
        )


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


def _campaign(args: argparse.Namespace) -> None:
    _trials(args)
    parse_seeds(args.seeds)
    if args.retention_scenario is not None:
        try:
            check_scenario(args.retention_scenario)
        except UserError as exc:
            raise _fail("--retention-scenario", args.retention_scenario, str(exc)) from None


def _stream(args: argparse.Namespace) -> None:
    for flag, value in (("--data", args.data), ("--recording", args.recording)):
        if value is not None:
            _input_path(flag, value, "folder")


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
}

#: the scenario every command uses when none is given
DEFAULT_SCENARIO = "paper_sim"


def check(command: str, args: argparse.Namespace, parser: argparse.ArgumentParser) -> None:
    """Run every check on ``args`` of ``command``; raises :class:`UserError` on the first failure."""
    flags = {a.dest: a for a in parser._actions}
    check_numbers(command, args, flags)
    ns = vars(args)
    for dest in ("session_id",):
        if dest in ns and ns[dest] is not None and not str(ns[dest]).strip():
            raise _fail(_flag(flags, dest), ns[dest], "must not be empty")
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


def add_common_arguments(command: str, parser: argparse.ArgumentParser) -> None:
    """Flags every command shares: ``--no-progress`` and, for a folder ``--out``, ``--overwrite``."""
    dests = {a.dest for a in parser._actions}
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


def prepare_out(command: str, args: argparse.Namespace) -> Path | None:
    """After :func:`check`: with ``--overwrite``, move what ``--out`` holds to
    ``OUT.prev-<date>-<time>`` (except :data:`OUT_KEEP`); returns that folder, or ``None``."""
    if command in OUT_IS_FILE or not getattr(args, "overwrite", False) or getattr(args, "append", False):
        return None
    out = Path(args.out).resolve()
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
