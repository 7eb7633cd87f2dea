"""Walk the Go2 with the trot controller and report tracking, falls, slip and speed.

Writes ``DIR/summary.json`` and ``DIR/velocity.png`` (commanded vs measured velocity).
The world is a scenario (``--scenario``, built-in name or YAML path) or a flat plane of
one friction (``--friction``). Commands are fixed (``--cmd vx,vy,wz``, base frame, m/s and
rad/s) or random (``--random-commands``: piecewise constant, redrawn every 2-5 s, and
steered back towards the middle of the world near its edges). Planar slip per stance is
``||p(liftoff) - p(touchdown)||_xy`` of the foot centre (DESIGN.md), grouped by the ground
truth surface under the touchdown point, with touchdown and liftoff taken from the
simulator's contact events (first and last contact of a stance of >= 80 ms, contact gaps
under 20 ms merged): the physical stance. ``gait_events`` gives the same between the controller's touchdown and liftoff,
which come later than the physical touchdown, after the touchdown slide on slippery ground. The
summary also holds, per surface, the five contact indicators of the proprioceptive
``ContactTracker`` (median, p90, IQR) and its acceptance rate under ``indicators``.
Because the 22 mm foot sphere rolls as the leg sweeps (r * dtheta, ~1 cm per stance at
0.5 m/s), ``gait_events.rolling_corrected_slip_m`` also reports the displacement minus the rolling
r (phi x n), phi the foot link's rotation over the stance and n = z: the sliding alone.
A fall is counted, logged, and the robot is set back on its feet where it fell.

Example::

    go2trav walk --friction 0.45 --duration 20 --cmd 0.5,0,0 --seed 0 --out runs/walk_045
"""

from __future__ import annotations

import argparse
import math
import time

from common.angles import wrap_angle
from scripts.argcheck import DEFAULT_SCENARIO
from scripts.errors import UserError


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
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar (shown on a terminal "
                        "for walks of 60 s or more)")
    parser.add_argument("--out", required=True, help="run folder")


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


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from envs.go2.kinematics import FOOT_RADIUS_M
    from envs.go2.locomotion import ControllerConfig, TrotController, Walker
    from envs.go2.robot import Go2Robot
    from envs.world.sim import SimConfig, add_flat_ground, configure, connect
    from scripts.io import write_json_atomic

    if args.duration <= 0 or args.settle < 0:
        raise UserError(f"--duration must be > 0 and --settle >= 0, got {args.duration}, {args.settle}")
    if args.friction is not None and args.friction <= 0:
        raise UserError(f"--friction must be > 0, got {args.friction}")
    try:
        sim_cfg = SimConfig(time_step_s=args.dt)
    except ValueError as exc:
        raise UserError(f"--dt: {exc}") from None
    fixed = _parse_floats(args.cmd, 3, "--cmd") if args.cmd else None

    cid = connect(sim_cfg)
    world = None
    if args.friction is not None:
        add_flat_ground(cid, args.friction)
        flat_name = f"flat_mu{args.friction:g}"
        surface_at = lambda x, y: flat_name  # noqa: E731
        height_at = lambda x, y: 0.0  # noqa: E731
        bounds = (-40.0, -40.0, 40.0, 40.0)
        start = (0.0, 0.0, 0.0)
        world_desc = {"flat_friction": args.friction}
    else:
        from envs.world.terrain import build_world
        from scripts.errors import load_scenario_arg
        scenario = load_scenario_arg(args.scenario)
        world = build_world(scenario, cid)
        configure(cid, sim_cfg)
        gt = world.ground_truth
        surface_at = gt.surface_at
        height_at = lambda x, y: float(gt.height_at(x, y))  # noqa: E731
        bounds = (0.0, 0.0, scenario.size[0], scenario.size[1])
        start = scenario.start
        world_desc = {"scenario": scenario.name}
    if args.start:
        start = _parse_floats(args.start, 3, "--start")

    robot = Go2Robot(cid, time_step_s=args.dt, ground_height=height_at)
    ce = max(1, round(0.004 / args.dt))  # control tick 250 Hz, joint law every physics step
    ctrl = TrotController(robot, config=ControllerConfig(control_every=ce))
    walker = Walker(robot, ctrl)
    walker.reset(*start)
    from envs.session import proprio_mapping
    from traversability.contacts.proprio import ProprioSample
    from traversability.contacts.tracker import ContactTracker, summarize_outcomes

    tracker = ContactTracker(robot_mass_kg=robot.total_mass)   # the five indicators (issue 4)
    outcomes = []
    commands = RandomCommands(np.random.default_rng(args.seed), bounds) if fixed is None else None

    tick_s = args.dt * ce
    n_settle = int(round(args.settle / tick_s))
    n_walk = int(round(args.duration / tick_s))
    log_every = max(1, int(round(0.02 / tick_s)))
    rows = []          # t, cmd(3), measured(3)
    walk_start = walker.state.base_pos.copy()
    td_pos = [None] * 4
    td_rot = [None] * 4
    td_surface = [None] * 4
    slips: dict[str, list[float]] = {}
    rolled: dict[str, list[float]] = {}
    # planar slip between the simulator's own contact events (first contact to last), for
    # evaluation: the controller only declares touchdown once the foot loads, after a
    # slippery surface's touchdown slide is over
    phys_td: list = [None] * 4        # foot position at the stance's first contact
    phys_last: list = [None] * 4      # foot position at its latest contact
    phys_n = np.zeros(4, dtype=int)   # ticks since the first contact
    phys_gap = np.zeros(4, dtype=int)  # ticks since the latest contact
    phys_slips: dict[str, list[float]] = {}
    min_stance_ticks, max_gap_ticks = 20, 5   # >= 80 ms stances; bounces < 20 ms are merged
    from tqdm import tqdm
    progress = tqdm(total=round(args.settle + args.duration), unit="sim s", mininterval=2.0,
                    disable=True if args.no_progress or args.settle + args.duration < 60 else None)
    t0 = time.perf_counter()
    cmd = (0.0, 0.0, 0.0)
    for k in range(n_settle + n_walk):
        if k % int(round(1.0 / tick_s)) == 0 and k:
            progress.update(1)
        s = walker.state
        t = k * tick_s
        if k == n_settle:
            walk_start = s.base_pos.copy()
        if k >= n_settle:
            yaw = math.atan2(s.rot[1, 0], s.rot[0, 0])
            cmd = fixed if fixed is not None else commands(t - args.settle, s.base_pos[0], s.base_pos[1], yaw)
            walker.set_command(*cmd)
        ok = walker.step(ce)
        s = walker.state
        if ok:
            done = tracker.update(ProprioSample.from_mapping(proprio_mapping(s)))
            if k >= n_settle:
                outcomes.extend(done)
            in_contact = robot.contact_forces_ground_truth()[1]
            for i in range(4):
                if in_contact[i]:
                    if phys_td[i] is None:
                        phys_td[i], phys_n[i] = s.foot_pos[i].copy(), 0
                    phys_last[i], phys_gap[i] = s.foot_pos[i].copy(), 0
                elif phys_td[i] is not None:
                    phys_gap[i] += 1
                    if phys_gap[i] > max_gap_ticks:      # lifted off at the latest contact
                        if k >= n_settle and phys_n[i] - phys_gap[i] >= min_stance_ticks:
                            d = phys_last[i] - phys_td[i]
                            phys_slips.setdefault(str(surface_at(phys_td[i][0], phys_td[i][1])), []).append(
                                float(np.hypot(d[0], d[1])))
                        phys_td[i] = None
                if phys_td[i] is not None:
                    phys_n[i] += 1
        g = ctrl.gait
        if g.touchdown_event.any() or g.liftoff_event.any():
            foot_rot = s.rot @ robot.kin.foot_rotations_base(s.q)  # (4, 3, 3) foot-to-world
        for i in np.flatnonzero(g.touchdown_event):
            td_pos[i] = s.foot_pos[i].copy()
            td_rot[i] = foot_rot[i]
            td_surface[i] = str(surface_at(td_pos[i][0], td_pos[i][1]))
        for i in np.flatnonzero(g.liftoff_event):
            if td_pos[i] is not None and k >= n_settle:
                d = s.foot_pos[i] - td_pos[i]
                slips.setdefault(td_surface[i], []).append(float(np.hypot(d[0], d[1])))
                d_roll = d - FOOT_RADIUS_M * np.cross(_rotvec(foot_rot[i] @ td_rot[i].T), (0.0, 0.0, 1.0))
                rolled.setdefault(td_surface[i], []).append(float(np.hypot(d_roll[0], d_roll[1])))
            td_pos[i] = None
        if k >= n_settle and k % log_every == 0:
            c, sn = math.cos(yaw), math.sin(yaw)
            v = s.base_lin_vel
            rows.append((t, *cmd, c * v[0] + sn * v[1], -sn * v[0] + c * v[1], s.base_ang_vel[2]))
        if not ok:
            yaw = math.atan2(s.rot[1, 0], s.rot[0, 0])
            walker.reset(float(s.base_pos[0]), float(s.base_pos[1]), yaw)
            td_pos = [None] * 4
            phys_td = [None] * 4
            tracker.reset()
    wall_s = time.perf_counter() - t0
    progress.close()
    sim_s = (n_settle + n_walk) * tick_s

    arr = np.asarray(rows)
    err = np.abs(arr[:, 4:7] - arr[:, 1:4])
    summary = {
        "world": world_desc, "seed": args.seed, "dt_s": args.dt, "control_hz": 1.0 / tick_s,
        "command": list(fixed) if fixed else "random",
        "sim_s": round(sim_s, 3), "wall_s": round(wall_s, 3), "rtf": round(sim_s / wall_s, 2),
        "falls": walker.falls,
        "tracking": {"vx_mae": float(err[:, 0].mean()), "vy_mae": float(err[:, 1].mean()),
                     "wz_mae": float(err[:, 2].mean())},
        "per_surface": {name: {"touchdowns": len(phys_slips.get(name, [])),
                               "planar_slip_m": _stats(phys_slips.get(name, [])),
                               "gait_events": {"touchdowns": len(v), "planar_slip_m": _stats(v),
                                               "rolling_corrected_slip_m": _stats(rolled[name])}}
                        for name, v in sorted(slips.items())},
        "indicators": {name: summarize_outcomes([o for o in outcomes
                                                 if str(surface_at(*o.touchdown_pos_odom[:2])) == name])
                       for name in sorted({str(surface_at(*o.touchdown_pos_odom[:2])) for o in outcomes})},
        "final_pose": [float(x) for x in walker.state.base_pos],
        "planar_displacement_m": float(np.hypot(*(walker.state.base_pos - walk_start)[:2])),
    }
    write_json_atomic(f"{args.out}/summary.json", summary)
    _plot(arr, f"{args.out}/velocity.png")
    if world is not None:
        world.close()
    import pybullet as p
    p.disconnect(cid)
    print(f"sim {sim_s:.1f} s in {wall_s:.1f} s (rtf {sim_s / wall_s:.1f}), falls {walker.falls}, "
          f"mae vx {summary['tracking']['vx_mae']:.3f} vy {summary['tracking']['vy_mae']:.3f} "
          f"wz {summary['tracking']['wz_mae']:.3f}; wrote {args.out}/summary.json")
    return 0


def _stats(values: list[float]) -> dict[str, float]:
    import numpy as np
    if not values:
        return {"median": float("nan"), "p90": float("nan")}
    return {"median": float(np.median(values)), "p90": float(np.percentile(values, 90))}


def _rotvec(R):
    """Rotation vector (axis * angle, rad) of a rotation matrix."""
    import numpy as np
    angle = float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))
    axis = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = np.linalg.norm(axis)
    return axis * (angle / n) if n > 1e-12 else np.zeros(3)


def _plot(arr, path: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from scripts.io import save_figure_atomic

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
