"""Errors shared by the command-line entry points, and the argument parsers that raise them."""

from __future__ import annotations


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
