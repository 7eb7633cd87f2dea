"""The closed loop shared by collect, map and trials: sim ticks -> pipeline -> commands.

``drive`` runs a :class:`envs.session.Go2Session` with a
:class:`traversability.pipeline.TraversabilityPipeline` attached: every control tick's state
goes to ``pipeline.on_proprio`` (contact outcomes and causal samples), every camera frame
(2 Hz) to ``pipeline.on_frame`` (association history and, with a model, the map), and a
command function is asked for (vx, vy, wz) at ``command_hz`` (10 Hz). A fall is counted and
the robot recovered where it fell; the contact tracker restarts so no stance straddles it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

from envs.session import Go2Session, proprio_mapping, yaw_of
from traversability.pipeline import CausalSample, TraversabilityPipeline
from traversability.proprio import ProprioSample


@dataclass
class RolloutStats:
    sim_s: float = 0.0
    wall_s: float = 0.0
    falls: int = 0
    frames: int = 0
    path_length_m: float = 0.0
    stopped_early: bool = False
    touchdowns: list = field(default_factory=list)   # (x, y) of every contact outcome

    @property
    def rtf(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("nan")


def drive(session: Go2Session, pipeline: TraversabilityPipeline,
          command: Callable[[float, float, float, float], tuple[float, float, float]],
          duration_s: float, on_samples: Callable[[list[CausalSample]], None] | None = None,
          stop: Callable[[Go2Session], bool] | None = None, command_hz: float = 10.0,
          progress=None, recover_falls: bool = True,
          on_tick: Callable[[object], None] | None = None) -> RolloutStats:
    """Run the loop for ``duration_s`` of sim time (or until ``stop(session)`` is true).

    ``command(t, x, y, yaw)`` returns the base-frame velocity command; ``stop`` is asked
    right after each command; ``on_tick(state)`` sees every control tick's robot state
    (not the falling one); ``progress`` is an optional tqdm bar advanced in sim seconds.
    With ``recover_falls=False`` a fall ends the run (``stats.falls == 1``).
    """
    stats = RolloutStats()
    t_wall = time.perf_counter()
    t0 = session.time_s
    next_cmd = t0
    s = session.state
    last_xy = (float(s.base_pos[0]), float(s.base_pos[1]))
    shown = 0.0
    while session.time_s - t0 < duration_s:
        t = session.time_s
        if t + 1e-9 >= next_cmd:
            s = session.state
            session.set_command(*command(t, float(s.base_pos[0]), float(s.base_pos[1]), yaw_of(s)))
            next_cmd += 1.0 / command_hz
            if stop is not None and stop(session):
                stats.stopped_early = True
                break
        tick = session.tick()
        if tick.fallen:
            stats.falls += 1
            if not recover_falls:
                break
            session.recover()
            pipeline.tracker.reset()
            continue
        if tick.frame is not None:
            pipeline.on_frame(tick.frame, robot_xy=(float(tick.state.base_pos[0]), float(tick.state.base_pos[1])))
            stats.frames += 1
        n_before = len(pipeline.outcomes)
        samples = pipeline.on_proprio(ProprioSample.from_mapping(proprio_mapping(tick.state, tick.foot_force)))
        for oc in pipeline.outcomes[n_before:]:
            stats.touchdowns.append((float(oc.touchdown_pos_odom[0]), float(oc.touchdown_pos_odom[1])))
        if samples and on_samples is not None:
            on_samples(samples)
        if on_tick is not None:
            on_tick(tick.state)
        xy = (float(tick.state.base_pos[0]), float(tick.state.base_pos[1]))
        stats.path_length_m += math.hypot(xy[0] - last_xy[0], xy[1] - last_xy[1])
        last_xy = xy
        if progress is not None and tick.state.stamp_s - t0 - shown >= 1.0:
            progress.update(round(tick.state.stamp_s - t0 - shown, 3))
            shown = tick.state.stamp_s - t0
    stats.sim_s = session.time_s - t0
    stats.wall_s = time.perf_counter() - t_wall
    return stats


def explore(session: Go2Session, pipeline: TraversabilityPipeline, seed: int, minutes: float,
            speed_mps: float = 0.5, surfaces: tuple[str, ...] | None = None,
            on_samples: Callable[[list[CausalSample]], None] | None = None,
            desc: str = "explore", progress: bool = True) -> tuple[RolloutStats, int]:
    """Walk a seeded exploration route (every surface, or only ``surfaces``) for ``minutes``
    of sim time with a tqdm bar; returns the rollout stats and the waypoints reached."""
    from dataclasses import replace

    from tqdm import tqdm

    from envs.exploration import ExplorationConfig, ExplorationRoute, WaypointFollower

    route = ExplorationRoute(session.ground_truth, seed, replace(ExplorationConfig(), max_speed_mps=speed_mps),
                             surfaces=surfaces)
    follower = WaypointFollower(route)
    bar = tqdm(total=round(60 * minutes), unit="sim s", desc=desc, disable=None if progress else True)
    try:
        stats = drive(session, pipeline, lambda t, x, y, yaw: follower.command(x, y, yaw), 60.0 * minutes,
                      on_samples=on_samples, progress=bar)
    finally:
        bar.close()
    return stats, follower.reached
