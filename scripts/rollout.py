"""The one drive loop shared by collect, map, stream, trials and walk: sim ticks -> pipeline -> commands.

:func:`drive` runs a :class:`envs.session.Go2Session` with a
:class:`traversability.pipeline.TraversabilityPipeline` attached: every control tick's state
goes to ``pipeline.on_proprio`` (contact outcomes and causal samples), every camera frame
(2 Hz) to ``pipeline.on_frame`` (association history and, with a model, the map), and a
command function is asked for (vx, vy, wz) at ``command_hz`` (10 Hz; ``None``: before every
control tick). A fall is counted and the robot recovered where it fell (``pipeline.reset()``
restarts the contact tracker so no stance straddles it), or it ends the run
(``recover_falls=False``, as in the trials).

The loop's state is explicit (:class:`RolloutState`, :class:`RolloutStats`); whatever else a
command wants to see goes through a small callback protocol modelled on Stable-Baselines3's
``BaseCallback``: ``on_rollout_start`` -> (``on_tick_start``, ``on_samples``, ``on_step``)* ->
``on_rollout_end``.
E_bad, path length and bad-ground time are counted by :class:`common.exposure.Exposure`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable, Sequence

from tqdm import tqdm

from common.defaults import WALK_SPEED_M_S
from common.exposure import Exposure
from envs.session import Go2Session, proprio_mapping, yaw_of
from envs.world.exploration import ExplorationConfig, ExplorationRoute, WaypointFollower
from traversability.contacts.proprio import ProprioSample
from traversability.pipeline import CausalSample, TraversabilityPipeline


@dataclass
class RolloutStats:
    sim_s: float = 0.0
    wall_s: float = 0.0
    falls: int = 0
    frames: int = 0
    stopped_early: bool = False
    touchdowns: list = field(default_factory=list)  # (x, y) of every contact outcome
    exposure: Exposure = field(default_factory=Exposure)

    @property
    def path_length_m(self) -> float:
        return self.exposure.path_length_m

    @property
    def rtf(self) -> float:
        return self.sim_s / self.wall_s if self.wall_s > 0 else float("nan")


@dataclass
class RolloutState:
    """Where the loop is: its start time, the next command time and the progress shown."""

    t0: float
    next_cmd_s: float
    shown_s: float = 0.0


class BaseCallback:
    """Hooks into :func:`drive` (SB3's ``BaseCallback`` lifecycle); override what you need."""

    def on_rollout_start(self, session: Go2Session, pipeline: TraversabilityPipeline) -> None:
        """Before the first tick."""

    def on_tick_start(self, session: Go2Session) -> None:
        """Before every control tick, after its command: the physics is at the instant whose
        state the tick reads (where a sensor samples)."""

    def on_samples(self, samples: list[CausalSample]) -> None:
        """Causal samples completed at this tick (never empty)."""

    def on_step(self, state) -> bool:
        """After every control tick that did not fall, with its robot state; False stops the run."""
        return True

    def on_rollout_end(self, stats: RolloutStats) -> None:
        """After the last tick."""


class TrajectoryCallback(BaseCallback):
    """Records the base's (x, y), rounded to mm, every ``every_s`` of sim time."""

    def __init__(self, every_s: float) -> None:
        self.every_s = every_s
        self.next_s = 0.0
        self.points: list[tuple[float, float]] = []

    def on_step(self, state) -> bool:
        if state.stamp_s >= self.next_s:
            self.points.append((round(float(state.base_pos[0]), 3), round(float(state.base_pos[1]), 3)))
            self.next_s += self.every_s
        return True


class ContinualCallback(BaseCallback):
    """Feeds every causal sample to a continual learner and deploys what it promotes."""

    def __init__(self, learner, pipeline: TraversabilityPipeline, session_id: str) -> None:
        self.learner, self.pipeline, self.session_id = learner, pipeline, session_id

    def on_samples(self, samples: list[CausalSample]) -> None:
        for smp in samples:
            x = self.learner.deployed.inputs(smp.descriptor[None], [smp.view_distance_m])[0]  # the model's input
            self.learner.observe(x, smp.y, smp.c, self.session_id, smp.touchdown_s)
        self.pipeline.set_model(self.learner.deployed)  # a promoted candidate serves the next frames


class _SamplesCallback(BaseCallback):
    def __init__(self, fn: Callable[[list[CausalSample]], None]) -> None:
        self.fn = fn

    def on_samples(self, samples: list[CausalSample]) -> None:
        self.fn(samples)


def drive(
    session: Go2Session,
    pipeline: TraversabilityPipeline,
    command: Callable[[float, float, float, float], tuple[float, float, float]],
    duration_s: float,
    on_samples: Callable[[list[CausalSample]], None] | None = None,
    stop: Callable[[Go2Session], bool] | None = None,
    command_hz: float | None = 10.0,
    progress=None,
    recover_falls: bool = True,
    callbacks: Sequence[BaseCallback] = (),
    favorable_at: Callable[[float, float], bool] | None = None,
) -> RolloutStats:
    """Run the loop for ``duration_s`` of sim time (or until ``stop(session)`` is true).

    ``command(t, x, y, yaw)`` returns the base-frame velocity command for the next control
    tick, from the latest state (its stamp ``t`` lags the physics by up to one tick); ``stop`` is asked
    right after each command; ``on_samples`` is a shorthand for a callback that only sees
    samples; ``progress`` is an optional tqdm bar advanced in sim seconds. With
    ``favorable_at(x, y)`` (ground truth) the stats' exposure also counts E_bad and the
    bad-ground time. With ``recover_falls=False`` a fall ends the run (``stats.falls == 1``).
    """
    callbacks = list(callbacks) + ([_SamplesCallback(on_samples)] if on_samples is not None else [])
    stats = RolloutStats()
    exposure = stats.exposure
    t_wall = time.perf_counter()
    st = RolloutState(t0=session.time_s, next_cmd_s=session.time_s)
    s = session.state
    exposure.start(float(s.base_pos[0]), float(s.base_pos[1]))

    def on_outcome(oc) -> None:
        x, y = float(oc.touchdown_pos_odom[0]), float(oc.touchdown_pos_odom[1])
        stats.touchdowns.append((x, y))
        if favorable_at is not None:
            exposure.add_touchdowns(1, not bool(favorable_at(x, y)))

    pipeline.on_outcome.append(on_outcome)
    for cb in callbacks:
        cb.on_rollout_start(session, pipeline)
    try:
        while session.time_s - st.t0 < duration_s:
            t = session.time_s
            if command_hz is None or t + 1e-9 >= st.next_cmd_s:
                s = session.state
                session.set_command(*command(t, float(s.base_pos[0]), float(s.base_pos[1]), yaw_of(s)))
                if command_hz is not None:
                    st.next_cmd_s += 1.0 / command_hz
                if stop is not None and stop(session):
                    stats.stopped_early = True
                    break
            for cb in callbacks:
                cb.on_tick_start(session)
            tick = session.tick()
            if tick.fallen:
                stats.falls += 1
                if not recover_falls:
                    break
                session.recover()
                pipeline.reset()
                continue
            if tick.frame is not None:
                pipeline.on_frame(tick.frame, robot_xy=(float(tick.state.base_pos[0]), float(tick.state.base_pos[1])))
                stats.frames += 1
            samples = pipeline.on_proprio(ProprioSample.from_mapping(proprio_mapping(tick.state, tick.foot_force)))
            if samples:
                for cb in callbacks:
                    cb.on_samples(samples)
            go_on = True
            for cb in callbacks:
                go_on = cb.on_step(tick.state) and go_on
            x, y = float(tick.state.base_pos[0]), float(tick.state.base_pos[1])
            exposure.add_position(x, y, None if favorable_at is None else not favorable_at(x, y))
            if progress is not None and tick.state.stamp_s - st.t0 - st.shown_s >= 1.0:
                progress.update(round(tick.state.stamp_s - st.t0 - st.shown_s, 3))
                st.shown_s = tick.state.stamp_s - st.t0
            if not go_on:
                stats.stopped_early = True
                break
    finally:
        pipeline.on_outcome.remove(on_outcome)
    stats.sim_s = session.time_s - st.t0
    stats.wall_s = time.perf_counter() - t_wall
    for cb in callbacks:
        cb.on_rollout_end(stats)
    return stats


def explore(
    session: Go2Session,
    pipeline: TraversabilityPipeline,
    seed: int,
    minutes: float,
    speed_mps: float = WALK_SPEED_M_S,
    surfaces: tuple[str, ...] | None = None,
    on_samples: Callable[[list[CausalSample]], None] | None = None,
    desc: str = "explore",
    progress: bool = True,
) -> tuple[RolloutStats, int]:
    """Walk a seeded exploration route (every surface, or only ``surfaces``) for ``minutes``
    of sim time with a tqdm bar; returns the rollout stats and the waypoints reached."""
    route = ExplorationRoute(
        session.ground_truth, seed, replace(ExplorationConfig(), max_speed_mps=speed_mps), surfaces=surfaces
    )
    follower = WaypointFollower(route)
    bar = tqdm(total=round(60 * minutes), unit="sim s", desc=desc, disable=None if progress else True)
    try:
        stats = drive(
            session,
            pipeline,
            lambda t, x, y, yaw: follower.command(x, y, yaw),
            60.0 * minutes,
            on_samples=on_samples,
            progress=bar,
        )
    finally:
        bar.close()
    return stats, follower.reached
