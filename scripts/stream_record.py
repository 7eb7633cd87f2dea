"""Record the continual-learning stream in a scenario: initial floor acquisition, ordered stream, tests.

The layout is the one ``go2trav stream --data`` reads (paper, Sec. IV-C):

* ``initial/``: a walk on the initial surface only (``floor``): the initial model is fitted
  and selected on it, and the learning rate calibrated (``traversability.continual.lr_calibration``);
* ``anchor/``: a separate walk on the initial surface, another route and seed: the gate's
  anchor, never used in fitting, selection, replay or calibration;
* ``stream/``: one continuous walk through the new surfaces in a fixed order, each visited
  for ``minutes_per_phase`` (waypoints only inside that surface), recorded once;
* ``test/``: independent acquisitions, one walk per surface with its own seed and session,
  used only for reporting.

Each part is a separate session (its own session id), so no contact appears in two parts.
"""

from __future__ import annotations

from pathlib import Path

from common.defaults import WALK_SPEED_M_S


def _walk(session, pipeline, writer, gt, surface, minutes, seed, sid, speed, progress, desc) -> dict:
    from scripts.rollout import explore

    kept = {"written": 0, "off_surface": 0}

    def on_samples(samples):
        for smp in samples:
            here = gt.surface_at(smp.x, smp.y_pos)
            if here != surface:  # a foot outside the phase's area: not part of this phase
                kept["off_surface"] += 1
                continue
            writer.append(smp.descriptor, smp.y, smp.c, sid, smp.touchdown_s, smp.foot, smp.x, smp.y_pos, here)
            kept["written"] += 1

    stats, _ = explore(
        session,
        pipeline,
        seed,
        minutes,
        speed,
        surfaces=(surface,),
        on_samples=on_samples,
        desc=desc,
        progress=progress,
    )
    return {**kept, "falls": stats.falls, "sim_s": round(stats.sim_s, 2), "wall_s": round(stats.wall_s, 2)}


def _start_on(gt, surface: str, seed: int) -> tuple[float, float, float]:
    from envs.world.exploration import ExplorationRoute

    x, y = ExplorationRoute(gt, seed, surfaces=(surface,)).next_waypoint()
    return float(x), float(y), 0.0


def stream_order(scenario, initial_surface: str, order: list[str] | None) -> list[str]:
    """The new surfaces in stream order: ``order``, or every surface but the initial one.

    Raises ValueError naming an initial surface or an order entry the scenario lacks.
    """
    names = list(scenario.surfaces)
    if initial_surface not in names:
        raise ValueError(f"initial surface {initial_surface!r} is not in the scenario ({', '.join(names)})")
    order = order or [n for n in names if n != initial_surface]
    unknown = sorted(set(order) - set(names))
    if unknown:
        raise ValueError(f"stream order names unknown surfaces {unknown} (known: {', '.join(names)})")
    return order


#: source the recording never runs: a change there keeps a recording valid
NOT_RECORDING: tuple[str, ...] = ("traversability/continual/", "traversability/learning/training.py")


def recording_key(
    scenario,
    initial_surface: str,
    order: list[str] | None,
    minutes: tuple[float, float, float],
    seed: int,
    speed: float = WALK_SPEED_M_S,
    controller=None,
    contacts=None,
) -> str:
    """Fingerprint of what a recording depends on: the scenario's contents, the settings, and
    the source of the simulator and contact code (``envs/``, ``traversability/`` except
    :data:`NOT_RECORDING` -- the continual learner and the optimiser, which only replay it).

    ``go2trav stream`` reuses a recording only when its key matches, so a changed controller
    (its code or its configuration, ``controller``: a ControllerConfig, default the defaults),
    contact tracker (``contacts``: a ContactTrackerConfig, default the defaults), scenario or
    minute budget records anew instead of reusing stale contacts.
    """
    import hashlib
    import json

    from common.config import config_to_dict
    from envs.go2.locomotion import ControllerConfig
    from traversability.contacts.config import ContactTrackerConfig

    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    h.update(
        json.dumps(
            {
                "scenario": repr(scenario),
                "initial": initial_surface,
                "order": stream_order(scenario, initial_surface, order),
                "minutes": list(minutes),
                "seed": seed,
                "speed": speed,
                "controller": config_to_dict(controller if controller is not None else ControllerConfig()),
                "contacts": config_to_dict(contacts if contacts is not None else ContactTrackerConfig()),
            }
        ).encode()
    )
    for package in ("envs", "traversability"):
        for f in sorted((root / package).rglob("*")):
            rel = f.relative_to(root).as_posix()
            if f.suffix in (".py", ".yaml") and f.is_file() and not rel.startswith(NOT_RECORDING):
                h.update(f.relative_to(root).as_posix().encode())
                h.update(f.read_bytes())
    return h.hexdigest()[:16]


def record_stream(
    scenario,
    out: Path,
    initial_surface: str = "floor",
    order: list[str] | None = None,
    initial_minutes: float = 4.0,
    minutes_per_phase: float = 3.0,
    test_minutes: float = 1.5,
    anchor_minutes: float = 3.0,
    seed: int = 0,
    speed: float = WALK_SPEED_M_S,
    progress: bool = True,
    controller=None,
    contacts=None,
) -> dict:
    """Record the four parts under ``out`` (walking with ``controller``, a ControllerConfig, and
    tracking contacts with ``contacts``, a ContactTrackerConfig; None: the defaults); returns
    counts per part and surface."""
    from collections import Counter

    from envs.go2.locomotion import ControllerConfig
    from envs.session import Go2Session, SessionConfig
    from scripts.io import write_json_atomic
    from traversability.contacts.config import ContactTrackerConfig
    from traversability.learning.dataset import ShardWriter, load_samples
    from traversability.perception.backbones import make_backbone
    from traversability.pipeline import PipelineConfig, TraversabilityPipeline

    order = stream_order(scenario, initial_surface, order)
    backbone = make_backbone("texture")
    controller = controller if controller is not None else ControllerConfig()
    pipeline_config = PipelineConfig(contacts=contacts if contacts is not None else ContactTrackerConfig())
    session = Go2Session(scenario, SessionConfig(controller=controller))
    gt = session.ground_truth

    log: list[dict] = []

    def phase(part_name: str, surface: str, minutes: float, phase_seed: int) -> None:
        """One walk on one surface: its own start on that surface, session id and tracker."""
        session.reset(_start_on(gt, surface, phase_seed))
        pipeline = TraversabilityPipeline(backbone, config=pipeline_config, robot_mass_kg=session.robot.total_mass)
        sid = f"{scenario.name}-{part_name}-{surface}-{phase_seed}"
        with ShardWriter(out / part_name) as writer:
            r = _walk(
                session,
                pipeline,
                writer,
                gt,
                surface,
                minutes,
                phase_seed,
                sid,
                speed,
                progress,
                f"{part_name}: {surface}",
            )
        log.append({"part": part_name, "surface": surface, "session_id": sid, **r})

    phase("initial", initial_surface, initial_minutes, seed)
    phase("anchor", initial_surface, anchor_minutes, seed + 50)
    for k, surface in enumerate(order):
        phase("stream", surface, minutes_per_phase, seed + 1 + k)
    for j, surface in enumerate([initial_surface] + order):
        phase("test", surface, test_minutes, seed + 100 + j)
    session.close()
    counts = {}
    for p in ("initial", "anchor", "stream", "test"):
        counts[p] = dict(Counter(load_samples(out / p).surface.tolist()))
    key = recording_key(
        scenario,
        initial_surface,
        order,
        (initial_minutes, minutes_per_phase, test_minutes, anchor_minutes),
        seed,
        speed,
        controller,
        contacts,
    )
    write_json_atomic(
        out / "recording.json",
        {
            "key": key,
            "scenario": scenario.name,
            "initial_surface": initial_surface,
            "order": order,
            "counts": counts,
            "seed": seed,
            "minutes": {
                "initial": initial_minutes,
                "phase": minutes_per_phase,
                "test": test_minutes,
                "anchor": anchor_minutes,
            },
            "phases": log,
        },
    )
    return counts
