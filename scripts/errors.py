"""Errors shared by the command-line entry points."""


class UserError(Exception):
    """A problem with what the user asked for; printed as one line, exit status 2."""
