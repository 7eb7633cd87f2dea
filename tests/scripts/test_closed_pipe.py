"""A reader that closes stdout early (``go2trav ... | head``) ends a command quietly, with
:data:`scripts.errors.CLOSED_PIPE_STATUS` and no traceback (scripts.errors.run_entry_point)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from scripts.errors import CLOSED_PIPE_STATUS

ROOT = Path(__file__).resolve().parents[2]

COMMANDS = {
    "go2trav": ["-m", "scripts.cli"],
    "quick_table": ["-m", "scripts.experiments.quick_table", "docs/results/full_steps"],
    "benchmark_readme": [
        "-m",
        "scripts.experiments.benchmark_readme",
        "variance=docs/results/benchmark/variance",
        "ema=docs/results/benchmark/ema",
    ],
    "bench_targets": ["-m", "scripts.bench_targets", "docs/bench/fifteenth_round/speed_full1.json"],
}


def _with_closed_stdout(args: list[str]) -> subprocess.CompletedProcess:
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the command writes a byte: every write fails
    try:
        return subprocess.run(
            [sys.executable, *args], stdout=write_end, stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=60
        )
    finally:
        os.close(write_end)


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_a_closed_pipe_ends_quietly(name):
    done = _with_closed_stdout(COMMANDS[name])
    assert "Traceback" not in done.stderr and "BrokenPipe" not in done.stderr, done.stderr
    assert done.returncode == CLOSED_PIPE_STATUS, (done.returncode, done.stderr)


def test_help_on_a_closed_pipe_ends_quietly():
    """argparse drops its own write errors (``ArgumentParser._print_message``), so --help exits 0."""
    done = _with_closed_stdout(["-m", "scripts.cli", "--help"])
    assert done.returncode == 0 and done.stderr == "", done.stderr


def test_the_same_commands_print_when_read():
    for name, args in COMMANDS.items():
        done = subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=60)
        assert done.returncode == 0 and done.stdout.strip(), (name, done.returncode, done.stderr)


def test_a_broken_pipe_elsewhere_is_not_hidden():
    """A BrokenPipeError that is not stdout's (a dead worker's pipe) still fails loudly."""
    code = (
        "import sys\nfrom scripts.errors import run_entry_point\n"
        "def main():\n    raise BrokenPipeError(32, 'a worker pipe')\n"
        "sys.exit(run_entry_point(main))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert done.returncode == 1 and "a worker pipe" in done.stderr
