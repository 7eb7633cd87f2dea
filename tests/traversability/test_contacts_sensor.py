"""ContactTracker with foot-force sensor flags: late reports, bounces, the torque fallback (synthetic)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.traversability.contact_streams import DT, one_foot_stream, run, sample_at, trapezoid_n
from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import ContactTracker, ContactTrackerConfig


def delayed(samples, flags_of_t, delay_samples):
    """The samples with sensor flags that describe the instant ``delay_samples`` earlier."""
    out = []
    for k, s in enumerate(samples):
        j = max(0, k - delay_samples)
        t_f = samples[j].stamp_s
        flags = np.array([flags_of_t(t_f), False, False, False])
        out.append(
            ProprioSample.from_mapping(
                {
                    **s.to_mapping(),
                    "contact_flags": flags,
                    "foot_force": np.where(flags, 60.0, 0.0),
                    "foot_force_stamp_s": t_f,
                }
            )
        )
    return out


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_late_flags_are_given_to_the_sample_they_describe(delay):
    on = lambda t: 0.12 - 1e-9 <= t < 0.26 - 1e-9  # noqa: E731
    tracker = ContactTracker()
    got = run(tracker, delayed(one_foot_stream(trapezoid_n), on, delay))
    assert len(got) == 1
    emitted_at, o = got[0]
    assert o.touchdown_s == pytest.approx(0.12) and o.liftoff_s == pytest.approx(0.26)
    # the outcome comes out once the report of the liftoff instant and the bounce look-ahead arrived
    assert emitted_at == pytest.approx(0.26 + delay * DT + tracker.config.sensor_bounce_s)
    assert tracker.sensor_samples == len(one_foot_stream(trapezoid_n)) and tracker.fallback_samples == 0


def test_a_short_unload_is_a_bounce_a_long_one_a_liftoff():
    bounce = lambda t: (0.12 <= t < 0.13) or (0.14 <= t < 0.26)  # noqa: E731  10 ms unload
    got = run(ContactTracker(), delayed(one_foot_stream(trapezoid_n), bounce, 1))
    assert len(got) == 1 and got[0][1].touchdown_s == pytest.approx(0.12)
    split = lambda t: (0.12 <= t < 0.16) or (0.19 <= t < 0.26)  # noqa: E731  30 ms unload
    got = run(ContactTracker(), delayed(one_foot_stream(trapezoid_n), split, 1))
    assert [round(o.touchdown_s, 3) for _, o in got] == [0.12, 0.19]
    got = run(
        ContactTracker(ContactTrackerConfig(sensor_bounce_s=0.0)), delayed(one_foot_stream(trapezoid_n), bounce, 1)
    )
    assert len(got) == 2


def test_torque_source_ignores_the_sensor_and_no_flags_fall_back():
    on = lambda t: 0.12 <= t < 0.26  # noqa: E731
    flagged = delayed(one_foot_stream(trapezoid_n), on, 1)
    torque = ContactTracker(ContactTrackerConfig(contact_source="torque"))
    by_torque = run(torque, flagged)
    plain = run(ContactTracker(), one_foot_stream(trapezoid_n))  # no sensor: the torque rule
    assert len(by_torque) == len(plain) == 1
    assert by_torque[0][1].touchdown_s == pytest.approx(plain[0][1].touchdown_s)
    assert by_torque[0][1].touchdown_s != pytest.approx(0.12)
    assert torque.fallback_samples == len(flagged) and torque.sensor_samples == 0


def test_the_sensor_stopping_mid_stance_hands_over_to_the_torque_rule():
    on = lambda t: 0.12 <= t < 0.26  # noqa: E731
    stream = one_foot_stream(trapezoid_n)
    k = int(round(0.2 / DT))
    tracker = ContactTracker()
    got = run(tracker, delayed(stream, on, 1)[:k] + stream[k:])
    assert len(got) == 1 and got[0][1].touchdown_s == pytest.approx(0.12)
    assert tracker.sensor_samples == k and tracker.fallback_samples == len(stream) - k


def test_config_refuses_unknown_sources_by_name():
    with pytest.raises(ValueError, match="contact_source"):
        ContactTrackerConfig(contact_source="vision")
    with pytest.raises(ValueError, match="grf_estimator"):
        ContactTrackerConfig(grf_estimator="qp")
    with pytest.raises(ValueError, match="sensor_bounce_s"):
        ContactTrackerConfig(sensor_bounce_s=-0.01)
    with pytest.raises(ValueError, match="LegDynamicsGrf"):
        ContactTracker(ContactTrackerConfig(grf_estimator="realised"))


def test_sample_checks_the_sensor_fields():
    s = sample_at(0.1, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="foot_force"):
        ProprioSample.from_mapping({**s.to_mapping(), "foot_force": [1.0, 2.0]})
    with pytest.raises(ValueError, match="foot_force_stamp_s"):
        ProprioSample.from_mapping({**s.to_mapping(), "foot_force_stamp_s": 0.2})
    assert s.contact_stamp_s == 0.1
