"""``LABEL=DIR`` arguments of the README printers (``stream_readme``, ``benchmark_readme``): each run's
``DIR/summary.json`` under its label, or a one-line :class:`~scripts.errors.UserError`."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping, Sequence

from scripts.errors import UserError


def labelled_folders(pairs: Sequence[str], what: str = "run") -> dict[str, str]:
    """``{label: DIR}`` from ``LABEL=DIR`` arguments (a repeated label: the last); none, or a
    malformed one, raises a one-line UserError."""
    if not pairs:
        raise UserError(f"give at least one LABEL=DIR (a {what} folder)")
    folders: dict[str, str] = {}
    for pair in pairs:
        label, sep, folder = pair.partition("=")
        if not sep or not label or not folder:
            raise UserError(f"expected LABEL=DIR, got {pair!r}")
        folders[label] = folder
    return folders


def read_summaries(
    folders: Mapping[str, str], required: Sequence[str] = (), what: str = "run"
) -> dict[str, dict[str, Any]]:
    """``{label: DIR/summary.json}``; an unreadable file or a summary without one of ``required``'s
    keys raises a one-line UserError naming the ``LABEL=DIR`` argument."""
    out: dict[str, dict[str, Any]] = {}
    for label, folder in folders.items():
        pair, path = f"{label}={folder}", Path(folder) / "summary.json"
        try:
            summary = json.loads(path.read_text())
            missing = [k for k in required if k not in summary]
        except (OSError, ValueError, TypeError) as exc:
            raise UserError(f"{pair}: {str(path)!r} cannot be read ({type(exc).__name__}: {exc})") from None
        if missing:
            raise UserError(f"{pair}: {str(path)!r} is not a {what} summary (no key {missing[0]!r})")
        out[label] = summary
    return out


def read_labelled_summaries(
    pairs: Sequence[str], required: Sequence[str] = (), what: str = "run"
) -> dict[str, dict[str, Any]]:
    """:func:`read_summaries` of :func:`labelled_folders`: ``LABEL=DIR`` arguments to their summaries."""
    return read_summaries(labelled_folders(pairs, what), required, what)
