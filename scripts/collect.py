"""Collect causal visual-contact samples by walking an exploration route through every surface.

Example::

    go2trav collect --scenario paper_sim --minutes 10 --seed 0 --out runs/collect

The Go2 trots along a seeded route that visits every surface (waypoints deep inside each
surface region, a heading follower at 10 Hz); the body camera (288 x 288, 2 Hz) feeds the
frozen backbone and the 5 cm association history; each accepted contact is associated with
the newest earlier frame covering its touchdown cell and appended to ``OUT/shard_*.npz``
(written atomically: killing the run leaves every written shard loadable). Writes
``OUT/summary.json`` with ``{"samples", "rejected", "per_surface": {name: count}, "sim_s",
"wall_s"}`` plus contact, association and fall counts.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np

from common.defaults import WALK_SPEED_M_S
from envs.go2.camera import CameraConfig
from envs.go2.locomotion import ControllerConfig
from envs.session import Go2Session, SessionConfig
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.config import ROOT_BINDINGS, experiment_contacts, experiment_controller
from scripts.errors import UserError, load_scenario_arg
from scripts.io import write_json_atomic
from scripts.rollout import explore
from traversability.contacts.config import ContactTrackerConfig
from traversability.learning.dataset import ShardWriter, load_samples, shard_paths
from traversability.perception.association import AssociationConfig
from traversability.perception.backbones import make_backbone
from traversability.pipeline import PipelineConfig, TraversabilityPipeline


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in name or scenario YAML path")
    parser.add_argument("--minutes", type=float, required=True, help="simulated walking time, minutes")
    parser.add_argument("--seed", type=int, default=0, help="seed of the exploration route")
    parser.add_argument(
        "--backbone",
        default="texture",
        choices=("texture", "dinov3"),
        help="frozen image backbone of the descriptors (dinov3 needs the dino extra)",
    )
    parser.add_argument(
        "--speed",
        type=float,
        default=WALK_SPEED_M_S,
        help="walking speed on the route, m/s",
    )
    parser.add_argument(
        "--views", type=int, default=1, help="pre-touchdown views per contact (1 = the paper's most recent frame)"
    )
    parser.add_argument(
        "--view-age",
        type=float,
        default=None,
        help="oldest pre-touchdown view (s) the association may use (default: the paper's 5 s); with --views, "
        "older views are farther ones (at 0.5 m/s and 2 Hz, 5 s reach about 2.5 m)",
    )
    parser.add_argument("--session-id", default=None, help="session id stored with each sample")
    parser.add_argument("--out", required=True, help="output folder (shards + summary.json)")
    parser.add_argument(
        "--append", action="store_true", help="add shards to a folder that already holds some (default: refuse)"
    )
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")


def collect(
    scenario,
    minutes: float,
    seed: int,
    out: Path,
    backbone: str = "texture",
    speed: float = WALK_SPEED_M_S,
    session_id: str | None = None,
    progress: bool = True,
    views: int = 1,
    view_age_s: float | None = None,
    controller: ControllerConfig = ControllerConfig(),
    contacts: ContactTrackerConfig = ContactTrackerConfig(),
) -> dict:
    """Walk and record; returns the summary dict (also written to ``out/summary.json``)."""
    assoc = AssociationConfig()
    if view_age_s is not None:  # 2 Hz frames: the history holds at least the frames of that age
        assoc = AssociationConfig(max_age_s=view_age_s, max_frames=max(assoc.max_frames, int(4 * view_age_s) + 4))
    bb = make_backbone(backbone)
    cam = CameraConfig() if backbone == "texture" else CameraConfig(width_px=576, height_px=576)
    session = Go2Session(scenario, SessionConfig(camera=cam, controller=controller))
    gt = session.ground_truth
    pipeline = TraversabilityPipeline(
        bb,
        model=None,
        robot_mass_kg=session.robot.total_mass,
        config=PipelineConfig(association_views=views, association=assoc, contacts=contacts),
    )
    sid = session_id or f"{scenario.name}-collect-{seed}"
    per_surface: Counter = Counter()
    session.reset()

    with ShardWriter(out) as writer:

        def on_samples(samples):
            for smp in samples:
                surface = gt.surface_at(smp.x, smp.y_pos)
                writer.append(
                    smp.descriptor,
                    smp.y,
                    smp.c,
                    sid,
                    smp.touchdown_s,
                    smp.foot,
                    smp.x,
                    smp.y_pos,
                    surface,
                    view_distance_m=smp.view_distance_m,
                )
                per_surface[surface] += 1

        stats, reached = explore(
            session,
            pipeline,
            seed,
            minutes,
            speed,
            on_samples=on_samples,
            desc=f"collect {scenario.name}",
            progress=progress,
        )
    touchdowns = np.asarray(stats.touchdowns).reshape(-1, 2)
    contact_surfaces = Counter(gt.surface_at(touchdowns[:, 0], touchdowns[:, 1]).tolist()) if len(touchdowns) else {}
    summary = {
        "samples": pipeline.stats.samples,
        "rejected": pipeline.stats.rejected,
        "per_surface": {n: per_surface.get(n, 0) for n in gt.surface_names},
        "sim_s": round(stats.sim_s, 3),
        "wall_s": round(stats.wall_s, 3),
        "rtf": round(stats.rtf, 3),
        "contacts": pipeline.stats.contacts,
        "contacts_per_surface": {n: contact_surfaces.get(n, 0) for n in gt.surface_names},
        "unassociated": pipeline.stats.unassociated,
        "frames": pipeline.stats.frames,
        "ms_per_frame": round(pipeline.stats.as_dict()["ms_per_frame"], 2),
        "falls": stats.falls,
        "waypoints_reached": reached,
        "session_id": sid,
        "backbone": backbone,
        "scenario": scenario.name,
        "seed": seed,
        "views": views,
        "view_age_s": assoc.max_age_s,
    }
    write_json_atomic(out / "summary.json", folder_summary(out, summary))
    session.close()
    return summary


def _sessions_in(out: Path) -> dict:
    """session id -> {"samples", "per_surface"} of the shards already in ``out`` (empty when none)."""
    if not out.is_dir() or not shard_paths(out):
        return {}
    s = load_samples(out)
    found: dict = {}
    for sid in sorted(set(s.session_id.tolist())):
        mine = s.session_id == sid
        found[sid] = {"samples": int(mine.sum()), "per_surface": dict(Counter(s.surface[mine].tolist()))}
    return found


def append_session_id(base: str, taken) -> str:
    """``base``, or ``base-2``, ``base-3``, ... : the first not in ``taken`` (a rerun after a kill
    must not collide with its earlier samples on (session, stamp, foot))."""
    sid, k = base, 2
    while sid in taken:
        sid, k = f"{base}-{k}", k + 1
    return sid


def folder_summary(out: Path, this_session: dict) -> dict:
    """``this_session``'s summary with ``samples`` and ``per_surface`` counted over every shard of
    the folder, and ``sessions``: one entry per session id (earlier runs' statistics are kept
    from the previous summary.json when it has them)."""
    previous = {}
    try:
        for e in json.loads((out / "summary.json").read_text()).get("sessions", []):
            previous[e["session_id"]] = e
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        pass
    sessions = []
    per_surface: dict = {}
    total = 0
    for sid, counts in _sessions_in(out).items():
        base = (
            {k: v for k, v in this_session.items() if k != "sessions"}
            if sid == this_session["session_id"]
            else previous.get(sid, {})
        )
        sessions.append({**base, "session_id": sid, **counts})
        total += counts["samples"]
        for n, v in counts["per_surface"].items():
            per_surface[n] = per_surface.get(n, 0) + v
    return {
        **this_session,
        "samples": total,
        "per_surface": {**this_session["per_surface"], **per_surface},
        "samples_this_session": this_session["samples"],
        "sessions": sessions,
    }


#: flag dest -> experiment-tree key: a --config's ``scenario:`` and ``seed:`` are this command's
CONFIG_BINDINGS = ROOT_BINDINGS


def run(args: argparse.Namespace) -> int:
    if args.minutes <= 0:
        raise UserError(f"--minutes must be > 0, got {args.minutes}")
    scenario = load_scenario_arg(args.scenario)
    out = Path(args.out)
    if args.views < 1:
        raise UserError(f"--views must be >= 1, got {args.views}")
    if args.view_age is not None and not args.view_age > 0:
        raise UserError(f"--view-age must be > 0, got {args.view_age}")
    session_id = args.session_id
    if args.append:
        try:
            taken = _sessions_in(out)
        except (FileNotFoundError, ValueError) as exc:
            raise UserError(f"--append {out}: {exc}") from None
        if session_id is not None and session_id in taken:
            raise UserError(
                f"--session-id {session_id!r} already names {taken[session_id]['samples']} samples in "
                f"--out {out}; --append needs a new session id"
            )
        session_id = append_session_id(session_id or f"{scenario.name}-collect-{args.seed}", taken)
    s = collect(
        scenario,
        args.minutes,
        args.seed,
        out,
        args.backbone,
        args.speed,
        session_id,
        progress=not args.no_progress,
        views=args.views,
        view_age_s=args.view_age,
        controller=experiment_controller(args),
        contacts=experiment_contacts(args),
    )
    print(
        f"collected {s['samples']} samples ({s['rejected']} contacts rejected, {s['unassociated']} unassociated) "
        f"in {s['sim_s']:.0f} sim s / {s['wall_s']:.0f} wall s (x{s['rtf']:.2f}); wrote {out}"
    )
    return 0
