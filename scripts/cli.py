"""`go2trav`: one console command, one subcommand per experiment step.

Each subcommand lives in its own module under ``scripts/`` and exposes

* ``add_arguments(parser: argparse.ArgumentParser) -> None``
* ``run(args: argparse.Namespace) -> int`` (the exit status)

and a module docstring whose first line is the subcommand's help. Subcommands register
lazily: ``go2trav --help`` imports none of them and ``go2trav trials ...`` imports only
``scripts.trials``, so a subcommand module may import what it needs at the top. Add a
subcommand by adding one line to :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import tempfile
from typing import Iterator, Sequence

from scripts import argcheck
from scripts.argcheck_scope import check_scope
from scripts.errors import UserError, run_entry_point  # UserError re-exported for subcommands

#: subcommand name -> (module implementing it, one-line help = the module docstring's first line).
#: The help is written here so that ``go2trav --help`` imports no subcommand module;
#: ``tests/scripts/test_cli.py`` checks it against each module's docstring.
COMMANDS: dict[str, tuple[str, str]] = {
    "world": ("scripts.world", "Build a scenario's world and write its pictures and a summary."),
    "bench": ("scripts.bench", "Benchmark a component beside its ceiling or baseline, in one run."),
    "collect": (
        "scripts.collect",
        "Collect causal visual-contact samples by walking an exploration route through every surface.",
    ),
    "map": ("scripts.map_cmd", "Walk the exploration route with the pipeline live and measure the map (Delta tau)."),
    "trials": (
        "scripts.trials",
        "Closed-loop navigation trials: Offline vs CL-P, with oracle and naive baselines (paper, Sec. IV-D).",
    ),
    "campaign": (
        "scripts.campaign",
        "Campaign of navigation trials on unseen terrain: chains of trials that carry what was learned.",
    ),
    "reproduce": (
        "scripts.reproduce",
        "Reproduce the paper's experiments in one command: collect -> train -> map -> stream -> trials.",
    ),
    "stream": (
        "scripts.stream",
        "Continual-learning stream benchmark: CL-P vs Replay vs naive (paper Table II, Fig. 2).",
    ),
    "train": (
        "scripts.train",
        "Train the evidential regressor offline and report Table I (paper, Sec. III-C and IV-A).",
    ),
    "walk": ("scripts.walk", "Walk the Go2 with the trot controller and report tracking, falls, slip and speed."),
    "plan": (
        "scripts.plan",
        "Plan a path on a traversability costmap (lattice, BIT*, RRT* or AORRTC) and write path, figure and summary.",
    ),
    "benchmark": (
        "scripts.benchmark",
        "Generated-worlds benchmark: draw N unseen worlds, then collect, train, map and run trials on each.",
    ),
    "rl": ("scripts.rl", "Train a PPO agent (stable-baselines3, MultiInputPolicy) on a Go2 terrain env."),
}

__all__ = ["COMMANDS", "UserError", "build_parser", "main"]


@contextlib.contextmanager
def _without_pybullet_banner() -> Iterator[None]:
    """Drop the line pybullet's C extension prints on import ("pybullet build time: ...").

    It goes straight to file descriptor 2, so a command whose module imports the simulator
    would otherwise answer bad input with two lines instead of one. Everything else written
    to stderr meanwhile is passed on unchanged."""
    if "pybullet" in sys.modules:
        yield
        return
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as capture:
        os.dup2(capture.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            kept = [ln for ln in capture.read().splitlines(keepends=True) if not ln.startswith(b"pybullet build time:")]
            if kept:
                os.write(2, b"".join(kept))


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The ``go2trav`` parser. Subcommands register lazily: only ``only``'s module is imported
    (and its arguments added); ``only=None`` imports and registers every subcommand."""
    parser = argcheck.CliParser(
        prog="go2trav",
        description="Experience-driven traversability for a simulated Unitree Go2.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, doc) in COMMANDS.items():
        if only is not None and name != only:
            sub.add_parser(name, help=doc, add_help=False)
            continue
        with _without_pybullet_banner():  # the module, or what its add_arguments imports
            module = importlib.import_module(module_name)
            p = sub.add_parser(
                name, help=doc, description=(module.__doc__ or doc).strip(), formatter_class=argcheck.HelpFormatter
            )
            module.add_arguments(p)
        if not any(a.dest == "config" for a in p._actions):
            p.add_argument(
                "--config",
                metavar="YAML",
                dest="_config_path",
                default=None,
                help="experiment YAML (the tree of scripts.config, or a run's config.yaml); "
                "flags given here override it",
            )
        argcheck.add_common_arguments(name, p)
        p.set_defaults(_module=module, _parser=p)
    return parser


def command_list(parser: argparse.ArgumentParser) -> str:
    """``go2trav`` alone: usage and one line per command."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    width = max(len(n) for n in sub.choices)
    lines = ["usage: go2trav COMMAND [options]   (go2trav COMMAND --help for its flags and defaults)", "", "commands:"]
    lines += [f"  {a.dest:<{width}}  {a.help}" for a in sub._choices_actions]
    return "\n".join(lines) + "\n"


def _command_of(argv: Sequence[str]) -> str:
    """The subcommand named in ``argv`` ("" when none is: only the top-level help is built)."""
    for a in argv:
        if not a.startswith("-"):
            return a if a in COMMANDS else ""
    return ""


def _refuse_nonfinite(data: dict) -> None:
    """A NaN or infinite number in a ``--config`` file: one line naming its key (exit 2)."""
    from scripts.config_ranges import nonfinite_number
    from scripts.errors import UserError

    bad = nonfinite_number(data)
    if bad is not None:
        raise UserError(f"--config key {bad[0]!r}: must be a finite number, got {bad[1]!r}")


def parse_checked(parser: argparse.ArgumentParser, command: str, argv: list[str]) -> argparse.Namespace:
    """Parse with ``--config`` applied (see :mod:`scripts.config`), check the arguments
    (:mod:`scripts.argcheck`), resolve the experiment tree (``args.experiment``) and refuse a
    flag given where it does nothing (:mod:`scripts.argcheck_scope`): all that comes before any work."""
    from scripts import config as xc

    sub = parser._subparsers._group_actions[0].choices[command]
    own_config = any(a.dest == "config" for a in sub._actions)  # plan, stream, train: their own YAML
    file_tree: dict = {}
    rest, path = xc.split_config_argv(argv)
    if path is not None:
        argcheck.check_yaml("--config", str(path))
        data = xc.load_yaml(path)
        if not own_config or xc.is_experiment_file(data):
            argv, file_tree = rest, xc.run_file_tree(command, data)
            xc.apply_file_args(sub, command, data)
        else:  # the command's own sections: its loader checks the rest, this the numbers' finiteness
            _refuse_nonfinite(data)
    args = parser.parse_args(argv)
    module = args._module
    argcheck.check(command, args, args._parser)
    explicit = xc.explicit_dests(sub, argv[argv.index(command) + 1 :])
    bindings = dict(getattr(module, "CONFIG_BINDINGS", {}))
    if hasattr(args, "controller"):  # argcheck.WALKING_COMMANDS
        bindings["controller"] = ("controller.backend", None)
    args.experiment = xc.resolve(args, bindings, explicit, file_tree)
    xc.record_root_keys(args, bindings)  # --scenario/--seed hold the tree's: what the run uses and records
    check_scope(command, args, explicit, args.experiment, sub)  # a flag given where it does nothing
    return args


def _run(parser: argparse.ArgumentParser, command: str, argv: list[str]) -> int:
    """:func:`parse_checked`, then prepare ``--out``, run, and write ``config.yaml``."""
    from pathlib import Path

    from scripts import config as xc

    args = parse_checked(parser, command, argv)
    module = args._module
    argcheck.prepare_out(command, args)
    rc = int(module.run(args) or 0)
    out = getattr(args, "out", None)
    if rc == 0 and out is not None and Path(out).is_dir():
        xc.write_run_config(out, command, args, args.experiment)
        from scripts.platform_info import write_platform_record  # here: --help imports no command's modules

        write_platform_record(out)  # what the arithmetic ran on: results are deterministic per machine
    return rc


def main(argv: Sequence[str] | None = None) -> int:
    """The ``go2trav`` command: exit status 0, 1 (a step failed), 2 (bad input, one line), 130
    (interrupted) or 141 (stdout's reader closed early, :func:`scripts.errors.run_entry_point`)."""
    return run_entry_point(lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = _command_of(argv)
    parser = build_parser(command)
    if not argv:
        sys.stdout.write(command_list(parser))
        return 0
    try:
        if not command:
            parser.parse_args(argv)  # --help, or an error naming the missing or unknown command
            return 2
        return _run(parser, command, argv)
    except SystemExit as exc:  # --help (0) or a usage error, already printed in one line (2)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    except UserError as exc:
        print(f"go2trav {command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"go2trav {command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
