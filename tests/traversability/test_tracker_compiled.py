"""The tracker's compiled path (``grf.backend: compiled``, no realised force) against its Python path.

Both use the compiled GRF estimate; the compiled path moves the tracker's queues and stance rows
into kernels (:mod:`traversability.contacts.tracker_compiled`), so every outcome must be the
Python path's, bit for bit: same contacts, emitted at the same sample, with the same fields.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.traversability.contact_streams import DT, one_foot_stream, sample_at, trapezoid_n
from tests.traversability.test_contacts_sensor import delayed
from tests.traversability.test_grf_compiled import _walk_samples
from traversability.contacts import tracker_compiled
from traversability.contacts.grf import GrfConfig
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

COMPILED = GrfConfig(backend="compiled")


def _python_path(config: ContactTrackerConfig) -> ContactTracker:
    """A tracker with the compiled estimate on the Python path (what the compiled path replaces)."""
    tracker = ContactTracker(config)
    tracker._compiled = None
    tracker.reset()
    return tracker


def _emitted(tracker: ContactTracker, samples) -> list[tuple[int, object]]:
    return [(k, o) for k, s in enumerate(samples) for o in tracker.update(s)]


def _assert_same_outcomes(got, want) -> None:
    """Outcomes emitted at the same samples, every field equal (NaN where NaN)."""
    assert [k for k, _ in got] == [k for k, _ in want]
    for (_, a), (_, b) in zip(got, want):
        for f in dataclasses.fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if isinstance(x, np.ndarray):
                assert np.array_equal(x, y, equal_nan=True), f.name
            else:
                assert x == y or (x != x and y != y), f.name


def _assert_identical(samples, **settings) -> list:
    config = ContactTrackerConfig(grf=COMPILED, **settings)
    fast = ContactTracker(config)
    assert fast._compiled is not None
    slow = _python_path(config)
    got = _emitted(fast, samples)
    _assert_same_outcomes(got, _emitted(slow, samples))
    assert (fast.sensor_samples, fast.fallback_samples) == (slow.sensor_samples, slow.fallback_samples)
    assert np.array_equal(fast.in_stance, slow.in_stance)
    return got


@pytest.fixture(scope="module")
def walk() -> list[ProprioSample]:
    samples = _walk_samples(700)
    assert all(s.contact_flags is not None and s.foot_force is not None for s in samples)
    return samples


def _without_flags(samples, drop) -> list[ProprioSample]:
    """The samples, those with ``drop(k)`` true without their sensor fields."""
    out = []
    for k, s in enumerate(samples):
        if drop(k):
            m = s.to_mapping() | {"contact_flags": None, "foot_force": None, "foot_force_stamp_s": None}
            s = ProprioSample.from_mapping(m)
        out.append(s)
    return out


@pytest.mark.parametrize(
    "settings",
    [
        {},
        {"contact_source": "torque"},
        {"max_sensor_delay_samples": 1},
        {"sensor_bounce_s": 0.0},
        {"sensor_bounce_s": 0.05},
    ],
    ids=["sensor", "torque", "delay-1", "no-bounce", "bounce-50ms"],
)
def test_a_walk_gives_the_python_paths_outcomes(walk, settings):
    assert len(_assert_identical(walk, **settings)) > 20


def test_a_sensor_that_drops_out_and_returns_hands_over_alike(walk):
    rng = np.random.default_rng(3)
    gaps = rng.random(len(walk)) < 0.05
    mixed = _without_flags(walk, lambda k: gaps[k] or 300 <= k < 380)
    assert len(_assert_identical(mixed)) > 20


def test_missing_measurements_come_out_alike(walk):
    """NaN entries (not measured) in a few samples' torques, rates, Jacobians, feet, orientation or
    base velocity: the same NaN indicators and confidences on both paths."""
    rng = np.random.default_rng(5)
    fields = ("tau", "dq", "foot_jacobians_base", "foot_pos_odom", "base_quat_odom", "base_lin_vel_odom")
    samples = []
    for s in walk:
        m = s.to_mapping()
        if rng.random() < 0.04:
            name = fields[rng.integers(len(fields))]
            arr = np.array(m[name])
            arr.reshape(-1)[rng.integers(arr.size)] = np.nan
            m[name] = arr
        samples.append(ProprioSample.from_mapping(m))
    for source in ("sensor", "torque"):
        assert len(_assert_identical(samples, contact_source=source)) > 20


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_late_flags_and_bounces_of_the_sensor_tests_come_out_alike(delay):
    for on in (
        lambda t: 0.12 - 1e-9 <= t < 0.26 - 1e-9,
        lambda t: (0.12 <= t < 0.13) or (0.14 <= t < 0.26),  # a 10 ms bounce
        lambda t: (0.12 <= t < 0.16) or (0.19 <= t < 0.26),  # a 30 ms unload: two contacts
    ):
        assert _assert_identical(delayed(one_foot_stream(trapezoid_n), on, delay))


def test_repeated_reports_and_flags_without_a_force_come_out_alike():
    """A sensor warming up repeats its first report; flags that come without a force are final."""
    stream = one_foot_stream(trapezoid_n)
    samples = []
    for k, s in enumerate(stream):
        t_f = stream[max(0, k - 2) if k > 10 else 0].stamp_s  # the first report repeated 11 times
        flags = np.array([0.12 <= t_f < 0.26, False, True, False])
        samples.append(ProprioSample.from_mapping(s.to_mapping() | {"contact_flags": flags, "foot_force_stamp_s": t_f}))
    assert _assert_identical(samples)


def test_the_ring_and_the_rows_grow_without_changing_anything(walk, monkeypatch):
    """Tiny first capacities: a long wait for flags and long stances make both arrays grow."""
    monkeypatch.setattr(tracker_compiled, "_QUEUE_SLOTS", 2)
    monkeypatch.setattr(tracker_compiled, "_ROW_SLOTS", 4)
    assert _assert_identical(walk, max_sensor_delay_samples=12, sensor_bounce_s=0.05)
    # a foot that stays loaded for 2000 samples, its flags 5 samples late; then the sensor stops
    # and the torque rule sees it unload
    stance = [sample_at(k * DT, np.tile([0.0, 0.0, 60.0], (4, 1))) for k in range(2000)]
    unloaded = [sample_at(k * DT, np.zeros((4, 3))) for k in range(2000, 2010)]
    got = _assert_identical(delayed(stance, lambda t: t > 0.01, 5) + unloaded)
    assert len(got) == 1 and got[0][1].n_samples > 1900


def test_reset_forgets_the_queue_and_the_stances(walk):
    reused = ContactTracker(ContactTrackerConfig(grf=COMPILED))
    for s in walk[:137]:  # stop with samples queued and stances open
        reused.update(s)
    assert reused.in_stance.any()
    reused.reset()
    assert not reused.in_stance.any() and reused.sensor_samples == 0
    fresh = ContactTracker(ContactTrackerConfig(grf=COMPILED))
    want = _emitted(fresh, walk[200:])
    assert len(want) > 10
    _assert_same_outcomes(_emitted(reused, walk[200:]), want)


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copy_taken_mid_walk_goes_on_as_the_original_does(walk, how):
    """The copy owns its arrays (and the read-only views the kernels read are made again from them)."""
    import copy
    import pickle

    tracker = ContactTracker(ContactTrackerConfig(grf=COMPILED))
    for s in walk[:137]:  # samples queued and stances open
        tracker.update(s)
    twin = copy.deepcopy(tracker) if how == "deepcopy" else pickle.loads(pickle.dumps(tracker))
    want = _emitted(tracker, walk[137:])
    assert len(want) > 10
    _assert_same_outcomes(_emitted(twin, walk[137:]), want)


def test_only_the_compiled_estimate_without_the_realised_force_takes_the_compiled_path():
    from envs.go2.kinematics import go2_urdf_path
    from traversability.contacts.grf_realised import LegDynamicsGrf

    assert ContactTracker(ContactTrackerConfig())._compiled is None
    assert ContactTracker(ContactTrackerConfig(grf=COMPILED))._compiled is not None
    realised = LegDynamicsGrf(go2_urdf_path(), COMPILED)
    assert ContactTracker(ContactTrackerConfig(grf=COMPILED), realised_grf=realised)._compiled is None


_FRESH_PROCESS = """
from tests.traversability.contact_streams import one_foot_stream, trapezoid_n
from tests.traversability.test_contacts_sensor import delayed
from tests.traversability.test_grf_compiled import _walk_samples
from traversability.contacts import tracker_kernels
from traversability.contacts.grf import GrfConfig
from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig

names = ("tracker_sensor", "tracker_resolve", "tracker_advance")
kernels = [getattr(tracker_kernels, n) for n in names]
tracker = ContactTracker(ContactTrackerConfig(grf=GrfConfig(backend="compiled")))
assert tracker.kernel_load_ms > 0.0
before = [len(k.signatures) for k in kernels]
assert min(before) >= 1, before
stream = one_foot_stream(trapezoid_n)
samples = delayed(stream, lambda t: 0.12 <= t < 0.26, 1)[:150] + stream[150:]  # the sensor stops
for s in samples:
    tracker.update(s)
assert tracker.sensor_samples and tracker.fallback_samples
assert [len(k.signatures) for k in kernels] == before, before
print("ok")
"""


def test_the_tracker_kernels_load_when_the_tracker_is_built_not_in_its_first_samples():
    """In a fresh interpreter, so that no earlier test's calls have compiled those types already."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    run = subprocess.run([sys.executable, "-c", _FRESH_PROCESS], cwd=root, capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr[-2000:]


def test_the_tracker_kernels_pin_the_estimate_they_compile_in():
    """numba's cache checks only a kernel's own file: a change to ``grf_kernels.py`` must come with
    a new pin in ``tracker_kernels.py`` (until then its kernels compile afresh in every process)."""
    from traversability.contacts import tracker_kernels

    assert tracker_kernels.grf_kernels_sha256() == tracker_kernels.GRF_KERNELS_SHA256, (
        "grf_kernels.py changed: set tracker_kernels.GRF_KERNELS_SHA256 to its new sha256"
    )
    assert tracker_kernels._CACHE
