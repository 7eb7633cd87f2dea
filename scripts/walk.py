"""Walk the Go2 with the trot controller and report tracking, falls, slip and speed.

Writes ``DIR/summary.json`` and ``DIR/velocity.png`` (commanded vs measured velocity).
The world is a scenario (``--scenario``, built-in name or YAML path) or a flat plane of
one friction (``--friction``). Commands are fixed (``--cmd vx,vy,wz``, base frame, m/s and
rad/s) or random (``--random-commands``: piecewise constant, redrawn every 2-5 s, and
steered back towards the middle of the world near its edges).

One stance definition: every stance is the proprioceptive ``ContactTracker``'s, fed by
the simulated Go2 foot-force sensor (``envs/foot_sensor.py``; ``--no-foot-sensor`` turns
it off and the tracker falls back to its torque rule, which ``contact_detection`` in the
summary says). Per surface (the ground truth under the touchdown point): the number of
tracker contacts, planar slip ``||p(t_lo) - p(t_td)||_xy`` of the foot centre (median,
p90), the five indicators (median, p90, IQR, acceptance rate), and a traction table:
the traction index mean ||F_t|| / (|mean F_n| + 1 N) over each tracker stance from the
tracker (the paper's torque-based GRF), the realised-force option (torques minus the leg's
dynamics, ``traversability/grf_realised.py``), the stance QP's command and PyBullet's true
contact forces (split along world z), medians over stances. ``ground_truth`` holds, for
validation only, the simulator's figures over the same stances: the lag of the tracker's
touchdown after the first physical contact and of its liftoff after the last (one control
tick resolution) and the true mean normal force.
A fall is counted, logged, and the robot is set back on its feet where it fell (its clock
goes on). The walk is a :class:`envs.session.Go2Session` (on the scenario, or on
:func:`envs.world.terrain.build_flat_world`) driven by :func:`scripts.rollout.drive`, the one
drive loop, with a command every control tick.

Example::

    go2trav walk --friction 0.45 --duration 20 --cmd 0.5,0,0 --seed 0 --out runs/walk_045
"""

from __future__ import annotations

import argparse
import dataclasses
import math

import numpy as np
from tqdm import tqdm

from common.angles import wrap_angle
from envs.go2.foot_sensor import FootForceSensorConfig
from envs.go2.kinematics import go2_urdf_path
from envs.session import Go2Session, SessionConfig, yaw_of
from envs.world.sim import SimConfig
from envs.world.terrain import build_flat_world
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.config import ROOT_BINDINGS, experiment_contacts, experiment_controller
from scripts.errors import UserError, load_scenario_arg
from scripts.io import save_figure_atomic, write_json_atomic
from scripts.rollout import BaseCallback, drive
from scripts.walk_truth import _surface_summary, _TruthLog
from traversability.contacts.grf_realised import LegDynamicsGrf
from traversability.pipeline import PipelineConfig, TraversabilityPipeline


def add_arguments(parser: argparse.ArgumentParser) -> None:
    world = parser.add_mutually_exclusive_group()
    world.add_argument("--scenario", default=DEFAULT_SCENARIO, help="built-in scenario name or YAML path")
    world.add_argument("--friction", type=float, default=None, help="flat plane of this friction instead")
    cmd = parser.add_mutually_exclusive_group(required=True)
    cmd.add_argument("--cmd", default=None, help="fixed command vx,vy,wz (m/s, m/s, rad/s)")
    cmd.add_argument("--random-commands", action="store_true", help="random piecewise-constant commands")
    parser.add_argument("--duration", type=float, required=True, help="walking time after the settle, s")
    parser.add_argument("--settle", type=float, default=2.0, help="standing time before the command, s")
    parser.add_argument("--start", default=None, help="x,y,yaw start pose (default: the scenario's start)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random commands")
    parser.add_argument("--dt", type=float, default=0.002, help="physics step, s (0.001 or 0.002)")
    parser.add_argument(
        "--no-progress",
        action="store_true",
        help="hide the progress bar (shown on a terminal for walks of 60 s or more)",
    )
    parser.add_argument("--out", required=True, help="run folder")
    parser.add_argument("--no-foot-sensor", action="store_true", help="no foot-force sensor: torque-rule contacts")


def _parse_floats(text: str, n: int, what: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise UserError(f"{what} must be {n} comma-separated numbers, got {text!r}")
    return vals


class RandomCommands:
    """Piecewise-constant random commands kept inside a rectangle [x0, x1] x [y0, y1].

    Each segment lasts U(2, 5) s with vx ~ U(-0.2, 0.6), vy ~ U(-0.2, 0.2), wz ~ U(-0.6, 0.6)
    (and a stand now and then); within ``margin_m`` of the edge the command turns the
    robot towards the centre instead.
    """

    def __init__(self, rng, bounds: tuple[float, float, float, float], margin_m: float = 2.5) -> None:
        self.rng = rng
        self.bounds = bounds
        self.margin = margin_m
        self.until = -1.0
        self.cmd = (0.0, 0.0, 0.0)
        self.homing = False

    def __call__(self, t: float, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        x0, y0, x1, y1 = self.bounds
        m = self.margin
        outside = not (x0 + m <= x <= x1 - m and y0 + m <= y <= y1 - m)
        inner = x0 + 2 * m <= x <= x1 - 2 * m and y0 + 2 * m <= y <= y1 - 2 * m
        if outside or (self.homing and not inner):
            self.homing = True
            heading = math.atan2((y0 + y1) / 2 - y, (x0 + x1) / 2 - x)
            err = wrap_angle(heading - yaw)
            self.until = -1.0
            return (0.4 if abs(err) < 0.5 else 0.0, 0.0, max(-0.6, min(0.6, 1.5 * err)))
        self.homing = False
        if t >= self.until:
            r = self.rng
            self.until = t + r.uniform(2.0, 5.0)
            if r.uniform() < 0.1:
                self.cmd = (0.0, 0.0, 0.0)
            else:
                self.cmd = (r.uniform(-0.2, 0.6), r.uniform(-0.2, 0.2), r.uniform(-0.6, 0.6))
        return self.cmd


class _WalkCommands:
    """The walk's command for each control tick: zero while standing (the first ``n_settle``
    ticks), then the fixed command or the random ones; remembers the last command and where
    walking began.

    :func:`scripts.rollout.drive` with ``command_hz=None`` asks before every control tick, so
    the k-th call is for tick k at ``k * tick_s`` (the latest state it is given is one tick
    older).
    """

    def __init__(self, settle_s: float, tick_s: float, fixed, random: RandomCommands | None) -> None:
        self.settle_s, self.tick_s = settle_s, tick_s
        self.n_settle = int(round(settle_s / tick_s))
        self.fixed, self.random = fixed, random
        self.current = (0.0, 0.0, 0.0)
        self.start_xy: tuple[float, float] | None = None
        self._k = 0

    def walking_at(self, k: int) -> bool:
        return k >= self.n_settle

    def __call__(self, t: float, x: float, y: float, yaw: float) -> tuple[float, float, float]:
        k, self._k = self._k, self._k + 1
        if not self.walking_at(k):
            return self.current
        if self.start_xy is None:
            self.start_xy = (x, y)
        t_walk = k * self.tick_s - self.settle_s  # random segments are timed from the end of the settle
        self.current = self.fixed if self.fixed is not None else self.random(t_walk, x, y, yaw)
        return self.current


class _WalkLog(BaseCallback):
    """What walk reports, per control tick: commanded vs measured velocity (every ``log_every``
    ticks once walking), the tracker's contact outcomes once walking, and the simulator's
    contact truth at the instant each tick's state is read (for validation)."""

    def __init__(self, commands: _WalkCommands, log_every: int) -> None:
        self.commands, self.log_every = commands, log_every
        self.rows: list[tuple] = []  # t, cmd(3), measured(3)
        self.outcomes: list = []
        self.truth = _TruthLog()

    def _tick_index(self, stamp_s: float) -> int:
        return round(stamp_s / self.commands.tick_s)

    def on_rollout_start(self, session, pipeline) -> None:
        self.session = session
        self._yaw = yaw_of(session.state)  # of the latest state, the one the command saw
        self._falls = session.falls
        pipeline.on_outcome.append(self._on_outcome)

    def _on_outcome(self, outcome) -> None:
        if self.commands.walking_at(self._tick_index(self.session.time_s)):
            self.outcomes.append(outcome)

    def on_tick_start(self, session) -> None:
        self._truth_now = session.robot.contact_forces_ground_truth()  # what this tick's state is read from

    def on_step(self, state) -> bool:
        if self.session.falls != self._falls:  # recovered from a fall: no contact event across it
            self._falls = self.session.falls
            self.truth.gap()
        gt_force, gt_contact, _ = self._truth_now
        self.truth.add(state.stamp_s, gt_force, gt_contact, self.session.controller.forces)
        k = self._tick_index(state.stamp_s)
        if self.commands.walking_at(k) and k % self.log_every == 0:
            c, sn = math.cos(self._yaw), math.sin(self._yaw)
            v = state.base_lin_vel
            vx, vy = c * v[0] + sn * v[1], -sn * v[0] + c * v[1]
            self.rows.append((k * self.commands.tick_s, *self.commands.current, vx, vy, state.base_ang_vel[2]))
        self._yaw = yaw_of(state)
        return True


#: flag dest -> experiment-tree key: a --config's ``scenario:`` and ``seed:`` are this command's
CONFIG_BINDINGS = ROOT_BINDINGS


def run(args: argparse.Namespace) -> int:
    if args.duration <= 0 or args.settle < 0:
        raise UserError(f"--duration must be > 0 and --settle >= 0, got {args.duration}, {args.settle}")
    if args.friction is not None and args.friction <= 0:
        raise UserError(f"--friction must be > 0, got {args.friction}")
    try:
        sim_cfg = SimConfig(time_step_s=args.dt)
    except ValueError as exc:
        raise UserError(f"--dt: {exc}") from None
    fixed = _parse_floats(args.cmd, 3, "--cmd") if args.cmd else None
    start = _parse_floats(args.start, 3, "--start") if args.start else None

    ce = max(1, round(0.004 / args.dt))  # control tick 250 Hz, joint law every physics step
    sensor_cfg = None if getattr(args, "no_foot_sensor", False) else FootForceSensorConfig(seed=args.seed)
    config = SessionConfig(
        sim=sim_cfg,
        controller=dataclasses.replace(experiment_controller(args), control_every=ce),
        camera=None,
        foot_sensor=sensor_cfg,
    )
    if args.friction is not None:
        session = Go2Session(None, config, world=build_flat_world(args.friction))
        bounds = (-40.0, -40.0, 40.0, 40.0)
        world_desc = {"flat_friction": args.friction}
    else:
        scenario = load_scenario_arg(args.scenario)
        session = Go2Session(scenario, config)
        bounds = (0.0, 0.0, scenario.size[0], scenario.size[1])
        world_desc = {"scenario": scenario.name}
    with session:
        session.reset(start)
        # the one stance definition: the tracker (sensor flags, torque rule without a sensor);
        # the realised-force option rides along for the traction table
        # (the tree's ``contacts``, whose GRF settings the realised-force option shares)
        contacts = experiment_contacts(args)
        pipeline = TraversabilityPipeline(
            None,
            config=PipelineConfig(contacts=contacts),
            robot_mass_kg=session.robot.total_mass,
            realised_grf=LegDynamicsGrf(go2_urdf_path(), contacts.grf),
        )
        tick_s = session.control_dt_s
        random = RandomCommands(np.random.default_rng(args.seed), bounds) if fixed is None else None
        commands = _WalkCommands(args.settle, tick_s, fixed, random)
        n_ticks = commands.n_settle + int(round(args.duration / tick_s))
        walk_log = _WalkLog(commands, log_every=max(1, int(round(0.02 / tick_s))))
        progress = tqdm(
            total=round(args.settle + args.duration),
            unit="sim s",
            mininterval=2.0,
            disable=True if args.no_progress or args.settle + args.duration < 60 else None,
        )
        # drive's clock is the latest state's stamp, one tick behind the physics (and 0 for the
        # first two ticks): a duration between n_ticks - 2 and n_ticks - 1 ticks runs n_ticks ticks
        stats = drive(
            session,
            pipeline,
            commands,
            (n_ticks - 1.5) * tick_s,
            command_hz=None,
            progress=progress,
            callbacks=[walk_log],
        )
        progress.close()
        tracker = pipeline.tracker
        sim_s = n_ticks * tick_s
        final = session.state.base_pos
        walk_start = commands.start_xy if commands.start_xy is not None else final[:2]
        falls = session.falls
        surface_at = session.ground_truth.surface_at

    arr = np.asarray(walk_log.rows)
    err = np.abs(arr[:, 4:7] - arr[:, 1:4])
    by_surface: dict[str, list] = {}
    for o in walk_log.outcomes:
        by_surface.setdefault(str(surface_at(*o.touchdown_pos_odom[:2])), []).append(o)
    if tracker.fallback_samples == 0:
        source = "foot_force_sensor"
    elif tracker.sensor_samples == 0:
        source = "torque (fallback: no foot-force sensor)"
    else:
        source = "mixed (sensor, torque fallback where a sample had no flags)"
    wall_s = stats.wall_s
    summary = {
        "world": world_desc,
        "seed": args.seed,
        "dt_s": args.dt,
        "control_hz": 1.0 / tick_s,
        "command": list(fixed) if fixed else "random",
        "sim_s": round(sim_s, 3),
        "wall_s": round(wall_s, 3),
        "rtf": round(sim_s / wall_s, 2),
        "falls": falls,
        "tracking": {
            "vx_mae": float(err[:, 0].mean()),
            "vy_mae": float(err[:, 1].mean()),
            "wz_mae": float(err[:, 2].mean()),
        },
        "contact_detection": {
            "source": source,
            "sensor_samples": tracker.sensor_samples,
            "fallback_samples": tracker.fallback_samples,
            "foot_sensor": None if sensor_cfg is None else dataclasses.asdict(sensor_cfg),
        },
        "per_surface": {name: _surface_summary(v, walk_log.truth) for name, v in sorted(by_surface.items())},
        "final_pose": [float(x) for x in final],
        "planar_displacement_m": float(np.hypot(final[0] - walk_start[0], final[1] - walk_start[1])),
    }
    write_json_atomic(f"{args.out}/summary.json", summary)
    _plot(arr, f"{args.out}/velocity.png")
    print(
        f"sim {sim_s:.1f} s in {wall_s:.1f} s (rtf {sim_s / wall_s:.1f}), falls {falls}, "
        f"mae vx {summary['tracking']['vx_mae']:.3f} vy {summary['tracking']['vy_mae']:.3f} "
        f"wz {summary['tracking']['wz_mae']:.3f}; contacts from {source}; wrote {args.out}/summary.json"
    )
    return 0


def _plot(arr, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    for ax, j, label in zip(axes, range(3), ("vx (m/s)", "vy (m/s)", "wz (rad/s)")):
        ax.plot(arr[:, 0], arr[:, 4 + j], lw=0.7, label="measured")
        ax.plot(arr[:, 0], arr[:, 1 + j], lw=1.2, label="commanded")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    save_figure_atomic(fig, path)
    plt.close(fig)
