"""`go2trav`: one console command, one subcommand per experiment step.

Each subcommand lives in its own module under ``scripts/`` and exposes

* ``add_arguments(parser: argparse.ArgumentParser) -> None``
* ``run(args: argparse.Namespace) -> int`` (the exit status)

and a module docstring whose first line is the subcommand's help. Heavy
imports (pybullet, torch, ompl) happen inside ``run`` so that ``go2trav --help``
stays instant. Add a subcommand by adding one line to :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from scripts import argcheck
from scripts.errors import UserError  # re-exported for subcommands

#: subcommand name -> module implementing it
COMMANDS: dict[str, str] = {
    "world": "scripts.world",
    "bench": "scripts.bench",
    "collect": "scripts.collect",
    "map": "scripts.map_cmd",
    "trials": "scripts.trials",
    "reproduce": "scripts.reproduce",
    "stream": "scripts.stream",
    "train": "scripts.train",
    "walk": "scripts.walk",
    "plan": "scripts.plan",
    "rl": "scripts.rl",
}

__all__ = ["COMMANDS", "UserError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    parser = argcheck.CliParser(
        prog="go2trav",
        description="Experience-driven traversability for a simulated Unitree Go2.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        doc = (module.__doc__ or name).strip().splitlines()[0]
        p = sub.add_parser(name, help=doc, description=(module.__doc__ or doc).strip(),
                           formatter_class=argcheck.HelpFormatter)
        module.add_arguments(p)
        argcheck.add_common_arguments(name, p)
        p.set_defaults(_module=module, _parser=p)
    return parser


def command_list(parser: argparse.ArgumentParser) -> str:
    """``go2trav`` alone: usage and one line per command."""
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    width = max(len(n) for n in sub.choices)
    lines = ["usage: go2trav COMMAND [options]   (go2trav COMMAND --help for its flags and defaults)", "",
             "commands:"]
    lines += [f"  {a.dest:<{width}}  {a.help}" for a in sub._choices_actions]
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv:
        sys.stdout.write(command_list(parser))
        return 0
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:   # --help (0) or a usage error, already printed in one line (2)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        argcheck.check(args.command, args, args._parser)
        argcheck.prepare_out(args.command, args)
        return int(args._module.run(args) or 0)
    except UserError as exc:
        print(f"go2trav {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"go2trav {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
