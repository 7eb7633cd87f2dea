"""Benchmark: contact tracking per control tick beside the session tick that produces its samples.

A paper_sim session (foot-force sensor on, no camera) trots at 0.5 m/s; its samples are
recorded, then replayed through ``ProprioSample.from_mapping`` and ``ContactTracker.update``
(sensor flags, as collect / map / trials use it; the torque rule; the sensor with the
realised-force option, as ``walk`` uses it), each with the reference GRF estimate and, as
``*_compiled``, with ``GrfConfig.backend: compiled`` (the numba kernels, equal to rounding).
Costs are CPU microseconds of this process per sample, medians over the repeats; ``*_vs_tick``
divides by the session tick's own cost (physics + controller + sensor, 2 physics steps)
measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import time


def _session_samples(ticks: int) -> tuple[list[dict], float]:
    from envs.session import Go2Session, SessionConfig, proprio_mapping
    from envs.world.scenario import load_scenario

    maps = []
    with Go2Session(load_scenario("paper_sim"), SessionConfig(camera=None)) as session:
        session.reset()
        session.set_command(0.5, 0.0, 0.0)
        c0 = time.process_time()
        for _ in range(ticks):
            tick = session.tick(want_frame=False)
            maps.append(proprio_mapping(tick.state, tick.foot_force))
        cpu = time.process_time() - c0
    return maps, cpu / ticks * 1e6


def _replay(maps: list[dict], mode: str, realised: bool, backend: str = "reference") -> tuple[float, int]:
    from envs.go2.kinematics import go2_urdf_path
    from traversability.contacts.grf import GrfConfig
    from traversability.contacts.grf_realised import LegDynamicsGrf
    from traversability.contacts.proprio import ProprioSample
    from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

    grf = GrfConfig(backend=backend)
    tracker = ContactTracker(
        ContactTrackerConfig(contact_source=mode, grf=grf),
        realised_grf=LegDynamicsGrf(go2_urdf_path(), grf) if realised else None,
    )
    outcomes = 0
    c0 = time.process_time()
    for m in maps:
        outcomes += len(tracker.update(ProprioSample.from_mapping(m)))
    return (time.process_time() - c0) / len(maps) * 1e6, outcomes


def bench(args: argparse.Namespace) -> dict:
    """Per-sample tracking cost and the session tick's, in CPU us (a dict for ``go2trav bench``)."""
    quick = bool(getattr(args, "quick", False))
    repeats = 1 if quick else max(1, int(getattr(args, "repeats", 3)))
    ticks = 500 if quick else 2500
    out: dict = {"scenario": "paper_sim", "ticks": ticks, "repeats": repeats}
    names = ("sensor", "torque", "sensor_realised")
    cases: dict[str, list[float]] = {n + sfx: [] for n in names for sfx in ("", "_compiled")}
    tick_us: list[float] = []
    n_out = {}
    for k in range(repeats):
        maps, us = _session_samples(ticks)
        tick_us.append(us)
        if k == 0:  # compile or load the GRF kernels before any timing
            _replay(maps[:20], "sensor", True, "compiled")
        for name in cases:
            backend = "compiled" if name.endswith("_compiled") else "reference"
            cost, n_out[name] = _replay(maps, name.split("_")[0], "realised" in name, backend)
            cases[name].append(cost)
    tick = statistics.median(tick_us)
    out["session_tick_cpu_us_median"] = round(tick, 1)
    for name, costs in cases.items():
        med = statistics.median(costs)
        out[f"tracker_{name}_cpu_us_median"] = round(med, 1)
        out[f"tracker_{name}_vs_tick"] = round(med / tick, 3)
        out[f"tracker_{name}_outcomes"] = n_out[name]
    return out


if __name__ == "__main__":  # run as a file, e.g. against another checkout's packages on PYTHONPATH
    import json
    import sys

    print(json.dumps(bench(argparse.Namespace(quick="--quick" in sys.argv, repeats=3))))
