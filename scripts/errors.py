"""Errors shared by the command-line entry points, and the argument parsers that raise them."""

from __future__ import annotations

import os
import sys
from typing import Callable

#: exit status when the reader of stdout went away (``| head``): 128 + SIGPIPE, as a C tool killed by it
CLOSED_PIPE_STATUS = 141


class UserError(Exception):
    """A problem with what the user asked for; printed as one line, exit status 2."""


def load_scenario_arg(name: str):
    """:func:`envs.world.scenario.load_scenario` for a command-line value: a missing, unreadable or
    malformed file becomes a one-line :class:`UserError` naming the key and value.

    Imports only the scenario module, so it validates before the simulator is loaded.
    """
    from envs.world.scenario import ScenarioError, load_scenario

    try:
        return load_scenario(name)
    except (ScenarioError, OSError) as exc:
        raise UserError(str(exc)) from None


def parse_weights_arg(text: str) -> tuple[float, ...]:
    """:func:`traversability.contacts.indicators.parse_weights` for ``--weights``, as a :class:`UserError`."""
    from traversability.contacts.indicators import parse_weights

    try:
        return parse_weights(text)
    except ValueError as exc:
        raise UserError(f"--weights: {exc}") from None


def _stdout_reader_gone() -> bool:
    """True when stdout is a pipe whose reading end is closed (poll reports an error on it)."""
    import select

    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & (select.POLLERR | select.POLLHUP) for _, events in poller.poll(0))
    except (AttributeError, OSError, ValueError):  # no poll (Windows) or no real stdout: cannot tell
        return False


def run_entry_point(main: Callable[[], int]) -> int:
    """``main()``, ending quietly with :data:`CLOSED_PIPE_STATUS` when stdout's reader closes early.

    ``go2trav ... | head`` closes the pipe after a few lines; the next write raises
    :class:`BrokenPipeError`, which Python would print as a traceback. Following the Python
    documentation's note on SIGPIPE (``signal`` module), stdout is flushed inside the guard and,
    on a closed pipe, pointed at ``os.devnull`` so the interpreter's own flush at exit cannot
    raise again. A :class:`BrokenPipeError` from anything else (a worker's pipe, a socket) is
    not this case and propagates.
    """
    try:
        rc = main()
        sys.stdout.flush()
        return rc
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return CLOSED_PIPE_STATUS
