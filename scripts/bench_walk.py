"""Benchmark: the ``go2trav walk`` command's real-time factor, as the command reports it.

Each repeat runs ``go2trav walk --scenario quick --cmd 0.5,0,0 --duration 20 --seed 0``
in this process (``--duration 8`` with ``--quick``) into a scratch folder and reads its
``summary.json``: ``rtf`` is sim s / wall s of the drive loop alone (physics, controller,
foot-force sensor, the contact tracker with the realised-force option, the ground-truth
log; no start-up, world building or plotting: docs/performance.md, "What `walk`'s
real-time factor measures"). 20 s at 0.5 m/s from the default start walks off the 8 m
world after 16.5 s, so the long run includes falls and recoveries (``falls``), as the
README's figures always have. The command's own progress lines and fall warnings are kept
out of the benchmark's output.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import logging
import statistics
import tempfile
from pathlib import Path


def _walk_args(out: Path, duration_s: float, experiment) -> argparse.Namespace:
    from scripts import walk

    parser = argparse.ArgumentParser()
    walk.add_arguments(parser)
    argv = ["--scenario", "quick", "--cmd", "0.5,0,0", "--duration", str(duration_s), "--seed", "0"]
    args = parser.parse_args(argv + ["--no-progress", "--out", str(out)])
    args.experiment = experiment  # the bench's tree: its controller
    return args


def bench(args: argparse.Namespace) -> dict:
    """Median, spread and each repeat's ``rtf`` of the walk command (a dict for ``go2trav bench``)."""
    from scripts import walk
    from scripts.config import experiment_controller

    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    duration_s = 8.0 if quick else 20.0
    runs = []
    session_log = logging.getLogger("envs.session")
    level = session_log.level
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            out = Path(tmp) / f"walk{k}"
            session_log.setLevel(logging.ERROR)  # the fall warnings of the long walk
            try:
                with contextlib.redirect_stdout(io.StringIO()):
                    walk.run(_walk_args(out, duration_s, getattr(args, "experiment", None)))
            finally:
                session_log.setLevel(level)
            summary = json.loads((out / "summary.json").read_text())
            runs.append({key: summary[key] for key in ("sim_s", "wall_s", "rtf", "falls")})
    rtfs = [r["rtf"] for r in runs]
    backend = experiment_controller(args).backend
    return {
        "command": "go2trav walk --scenario quick --cmd 0.5,0,0 --duration %g --seed 0 --controller %s"
        % (duration_s, backend),
        "controller": backend,
        "repeats": repeats,
        "runs": runs,
        "walk_command_rtf_median": round(statistics.median(rtfs), 3),
        "walk_command_rtf_min": min(rtfs),
        "walk_command_rtf_max": max(rtfs),
    }
