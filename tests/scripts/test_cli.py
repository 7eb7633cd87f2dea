"""The CLI registers subcommands lazily, and its one-line helps are the modules' docstrings."""

from __future__ import annotations

import importlib
import subprocess
import sys

import pytest

from scripts.cli import COMMANDS, build_parser


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_line_is_the_module_docstring(name):
    module_name, doc = COMMANDS[name]
    module = importlib.import_module(module_name)
    assert " ".join(module.__doc__.strip().splitlines()[0].split()) == doc
    assert callable(module.add_arguments) and callable(module.run)


def test_top_level_help_imports_no_subcommand():
    code = (
        "import sys, contextlib, io\nfrom scripts.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try: main(['--help'])\n    except SystemExit: pass\n"
        "print(sorted(m for m in sys.modules if m.startswith('scripts.') and m not in "
        "('scripts.cli', 'scripts.errors', 'scripts.argcheck', 'scripts.argcheck_paths', 'scripts.argcheck_commands',"
        " 'scripts.argcheck_scope', 'scripts.ranges', 'scripts.closed_loop_methods')))\n"
        "print('torch' in sys.modules, 'pybullet' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "[]" and out[1] == "False False"


#: the commands whose modules import the regressor when they register (their figures' and
#: maps' helpers): every other command checks its flags without torch
LOADS_THE_MODEL_TO_REGISTER = ("campaign", "map", "trials")


def test_a_usage_error_loads_no_torch():
    """A bad flag is rejected before torch is imported: the experiment tree
    (:mod:`scripts.config`) names the candidate optimisers without loading it."""
    commands = sorted(set(COMMANDS) - set(LOADS_THE_MODEL_TO_REGISTER))
    code = (
        "import sys, contextlib, io\nfrom scripts.cli import main\n"
        "with contextlib.redirect_stderr(io.StringIO()):\n"
        f"    rcs = [main([c, '--no-such-flag']) for c in {commands!r}]\n"
        "print(rcs, 'torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert len(commands) >= 10 and out.split("\n")[0] == f"{[2] * len(commands)} False"


def test_full_parser_registers_every_command():
    parser = build_parser()
    args = parser.parse_args(["trials", "--out", "x"])
    assert args.command == "trials" and args._module.__name__ == "scripts.trials"
