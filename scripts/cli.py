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
    parser = argparse.ArgumentParser(
        prog="go2trav",
        description="Experience-driven traversability for a simulated Unitree Go2.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        doc = (module.__doc__ or name).strip().splitlines()[0]
        p = sub.add_parser(name, help=doc, description=(module.__doc__ or doc).strip(),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._module.run(args) or 0)
    except UserError as exc:
        print(f"go2trav {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"go2trav {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
