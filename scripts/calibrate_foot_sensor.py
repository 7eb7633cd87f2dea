"""Calibrate the tracker's sensor bounce window on walks that no reported figure uses.

Rule: walk 12 s at 0.5 m/s on flat friction 0.8 and 0.25 (not among the reported 1.1 /
0.6 / 0.45 / 0.3), seed 1 (the reported walks use seed 0), with the default foot-force
sensor. A physical stance is a run of PyBullet foot contact at physics-step resolution
(gaps under 20 ms merged, as walk's ground truth used to merge them) that starts after the
command ramp. A stance is *found* when exactly one accepted tracker contact overlaps it
and that contact's t_td lies within 4 ms of the stance's first contact.
``ContactTrackerConfig.sensor_bounce_s`` is the smallest window of 10, 20, ..., 80 ms
that finds >= 95 % of the physical stances on both walks (the best one if none does).
Every window is tried on the same walks (one tracker per window). Result (2 cores, this
commit): worst share found 0.78 / 0.967 / 0.989 / 1.0 for 10 / 20 / 30 / 40+ ms, so 20 ms.
(A first round at 0.3 m/s on 0.6 and 0.25 found every stance with every window and could
not choose.) Not a ``go2trav`` command; run it as

    PYTHONPATH=. python -m scripts.calibrate_foot_sensor
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from scripts.errors import run_entry_point
from scripts.rollout import BaseCallback, drive

WINDOWS_S = (0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08)


def _physical_stances(t, contact, merge_s=0.02):
    """[(first contact, last contact)] per leg from per-step flags, gaps under merge_s merged."""
    out = []
    for leg in range(4):
        runs, start, last = [], None, None
        for ti, ci in zip(t, contact[:, leg]):
            if ci:
                if start is None or ti - last > merge_s:
                    if start is not None:
                        runs.append((start, last))
                    start = ti
                last = ti
        if start is not None:
            runs.append((start, last))
        out.append(runs[:-1])  # the last one may still be running
    return out


class _TrackerBank(BaseCallback):
    """A drive callback that owns the foot-force sensor and feeds every tick's sample to one
    tracker per bounce window (the session runs without a sensor of its own)."""

    def __init__(self, sensor_config, robot_mass_kg: float) -> None:
        from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

        self.sensor_config = sensor_config
        self.trackers = {
            w: ContactTracker(ContactTrackerConfig(sensor_bounce_s=w), robot_mass_kg=robot_mass_kg) for w in WINDOWS_S
        }
        self.outcomes = {w: [] for w in WINDOWS_S}

    def on_rollout_start(self, session, pipeline) -> None:
        from envs.go2.foot_sensor import make_foot_sensor

        self.sensor = make_foot_sensor(session.robot, self.sensor_config)

    def on_tick_start(self, session) -> None:
        self.reading = self.sensor.sample()  # at the instant this tick's state is read

    def on_step(self, state) -> bool:
        from envs.session import proprio_mapping
        from traversability.contacts.proprio import ProprioSample

        sample = ProprioSample.from_mapping(proprio_mapping(state, self.reading))
        for w, tr in self.trackers.items():
            self.outcomes[w] += tr.update(sample)
        return True


def calibrate_walk(friction: float, seconds: float = 12.0, speed: float = 0.5, seed: int = 1) -> dict:
    from envs.go2.foot_sensor import FootForceSensorConfig
    from envs.session import Go2Session, SessionConfig
    from envs.world.terrain import build_flat_world
    from traversability.pipeline import TraversabilityPipeline

    settle = 125
    n_ticks = settle + int(seconds / 0.004)
    calls = []

    def command(t, x, y, yaw):  # asked before every control tick (command_hz=None)
        calls.append(t)
        return (speed, 0.0, 0.0) if len(calls) > settle else (0.0, 0.0, 0.0)

    config = SessionConfig(camera=None, foot_sensor=None)
    with Go2Session(None, config, world=build_flat_world(friction)) as session:
        session.reset()
        robot = session.robot
        steps = []
        step = robot.step_simulation

        def logged_step():
            step()
            steps.append((robot.time_s, robot.contact_forces_ground_truth()[1]))

        robot.step_simulation = logged_step
        bank = _TrackerBank(FootForceSensorConfig(seed=seed), robot.total_mass)
        pipeline = TraversabilityPipeline(None, robot_mass_kg=robot.total_mass)
        # drive's clock lags the physics by one tick: this duration runs n_ticks control ticks
        stats = drive(
            session, pipeline, command, (n_ticks - 1.5) * 0.004, command_hz=None, recover_falls=False, callbacks=[bank]
        )
        if stats.falls:
            raise RuntimeError(f"the Go2 fell on friction {friction}")
    outcomes = bank.outcomes
    t = np.array([s[0] for s in steps])
    c = np.array([s[1] for s in steps])
    t_walk = settle * 0.004 + speed / 0.5 + 0.5  # after the command ramp (0.5 m/s^2)
    stances = [[r for r in runs if r[0] > t_walk] for runs in _physical_stances(t, c)]
    n = sum(len(s) for s in stances)
    found = {}
    for w in WINDOWS_S:
        ok = 0
        for leg in range(4):
            mine = [o for o in outcomes[w] if o.foot == leg and not o.rejected]
            for a, b in stances[leg]:
                over = [o for o in mine if o.touchdown_s <= b + 1e-9 and o.liftoff_s >= a - 1e-9]
                ok += len(over) == 1 and abs(over[0].touchdown_s - a) <= 0.004 + 1e-9
        found[w] = ok / n if n else float("nan")
    return {"friction": friction, "physical_stances": n, "found": found}


def main(argv: list[str] | None = None) -> int:
    argparse.ArgumentParser(
        prog="python -m scripts.calibrate_foot_sensor", description=__doc__.split("\n\n")[0]
    ).parse_args(argv)  # takes no arguments: --help, or exit 2 naming an unknown one
    walks = [calibrate_walk(mu) for mu in (0.8, 0.25)]
    worst = {w: min(r["found"][w] for r in walks) for w in WINDOWS_S}
    good = [w for w in WINDOWS_S if worst[w] >= 0.95]
    chosen = good[0] if good else max(WINDOWS_S, key=lambda w: worst[w])
    print(json.dumps({"walks": walks, "worst_found": worst, "sensor_bounce_s": chosen}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(run_entry_point(main))
