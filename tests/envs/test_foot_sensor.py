"""The simulated Go2 foot-force sensor and the ContactTracker that uses it, against PyBullet.

Issue 17, "Done when": walking at 0.5 m/s on friction 1.1, 0.45 and 0.3, the tracker's
touchdown lies within 2 ms of the first physical contact (median), its liftoff within
4 ms of the last, >= 95 % of contacts are accepted; with the sensor's default noise the
touchdown stays within 4 ms; the realised-force option's traction index is within 15 %
of PyBullet's true tangential/normal ratio (median over stances). Physical contact is
PyBullet's own, logged at every physics step. Per friction 3.5 s of simulated time; the
noise-free and the default sensor ride on the same walk (two sensors, two trackers).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")
pytest.importorskip("pinocchio")

from envs.go2.foot_sensor import FootForceSensor, FootForceSensorConfig  # noqa: E402

SETTLE_TICKS, WALK_TICKS = 125, 750  # 0.5 s standing, 3 s walking (4 ms ticks)


# ---------------------------------------------------------------- sensor model (no physics)


class _Fake(FootForceSensor):
    """The sensor model on scripted true forces."""

    def __init__(self, forces, config):
        self._forces = iter(forces)
        self._t = -1
        super().__init__(0, 0, [1, 2, 3, 4], self._clock, config)

    def _clock(self):
        return 0.004 * self._t

    def true_normal_force_n(self):
        self._t += 1
        return np.asarray(next(self._forces), float)


def test_model_bias_quantisation_saturation_latency_and_hysteresis():
    cfg = FootForceSensorConfig(noise_std_n=0.0, bias_n=1.3, quantum_n=1.0, saturation_n=100.0, latency_ticks=1)
    truth = [[0, 9, 50, 500], [0, 9.8, 50, 500], [4, 3, 0, 0], [20, 3, 0, 0]]
    sensor = _Fake(truth, cfg)
    r = [sensor.sample() for _ in truth]
    # one tick late: the first report repeats until the latency is filled, its stamp says so
    assert [x.stamp_s for x in r] == pytest.approx([0.0, 0.0, 0.004, 0.008])
    np.testing.assert_array_equal(r[0].force_n, [1, 10, 51, 100])  # bias, rounding, saturation
    np.testing.assert_array_equal(r[0].contact, [False, False, True, True])  # > 10 N: touchdown
    np.testing.assert_array_equal(r[2].force_n, [1, 11, 51, 100])
    np.testing.assert_array_equal(r[2].contact, [False, True, True, True])
    np.testing.assert_array_equal(r[3].force_n, [5, 4, 1, 1])
    np.testing.assert_array_equal(r[3].contact, [False, False, False, False])  # < 5 N: liftoff; 5 N: no touchdown
    sensor.reset()
    sensor._forces = iter([[0, 0, 0, 0]])
    assert sensor.sample().stamp_s == pytest.approx(0.016)  # after a reset: no report from before it


def test_noise_is_seeded():
    cfg = FootForceSensorConfig(noise_std_n=2.0, quantum_n=0.0, seed=3)
    a = [_Fake([[50] * 4] * 5, cfg).sample().force_n for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
    b = _Fake([[50] * 4] * 5, FootForceSensorConfig(noise_std_n=2.0, quantum_n=0.0, seed=4)).sample().force_n
    assert not np.array_equal(a[0], b) and np.all(np.abs(a[0] - 50) < 10)


@pytest.mark.parametrize(
    "key, value",
    [
        ("noise_std_n", -1.0),
        ("saturation_n", 0.0),
        ("latency_ticks", -1),
        ("latency_ticks", 0.5),
        ("quantum_n", float("nan")),
        ("liftoff_force_n", 12.0),
        ("touchdown_force_n", 500.0),
        ("quantum_n", 6.0),
        ("bias_n", float("inf")),
        ("enabled", "yes"),
    ],
)
def test_config_refuses_nonsense_by_name(key, value):
    name = "touchdown_force_n" if key == "liftoff_force_n" else key
    with pytest.raises(ValueError, match=name) as info:
        FootForceSensorConfig(**{key: value})
    assert "\n" not in str(info.value)


# ---------------------------------------------------------------- against PyBullet


def _walk(friction):
    from envs.go2.foot_sensor import make_foot_sensor
    from envs.go2.kinematics import go2_urdf_path
    from envs.session import Go2Session, SessionConfig, proprio_mapping
    from envs.world.terrain import build_flat_world
    from traversability.contacts.grf_realised import LegDynamicsGrf
    from traversability.contacts.proprio import ProprioSample
    from traversability.contacts.tracker import ContactTracker

    session = Go2Session(None, SessionConfig(camera=None, foot_sensor=None), world=build_flat_world(friction))
    try:
        session.reset()
        robot = session.robot
        steps = []  # (time after the step, contact flags) at every physics step
        step = robot.step_simulation

        def logged_step():
            step()
            steps.append((robot.time_s, robot.contact_forces_ground_truth()[1]))

        robot.step_simulation = logged_step
        sensors = {
            "clean": make_foot_sensor(robot, FootForceSensorConfig(noise_std_n=0.0)),
            "default": make_foot_sensor(robot, FootForceSensorConfig()),
        }
        trackers = {
            "clean": ContactTracker(robot_mass_kg=robot.total_mass, realised_grf=LegDynamicsGrf(go2_urdf_path())),
            "default": ContactTracker(robot_mass_kg=robot.total_mass),
        }
        outcomes = {k: [] for k in sensors}
        tick_t, tick_f = [], []
        for k in range(SETTLE_TICKS + WALK_TICKS):
            if k == SETTLE_TICKS:
                session.set_command(0.5, 0.0, 0.0)
            readings = {name: s.sample() for name, s in sensors.items()}
            tick_f.append(robot.contact_forces_ground_truth()[0])
            tick = session.tick()
            assert not tick.fallen, "the Go2 fell"
            tick_t.append(tick.state.stamp_s)
            for name, tr in trackers.items():
                done = tr.update(ProprioSample.from_mapping(proprio_mapping(tick.state, readings[name])))
                outcomes[name] += [o for o in done if o.touchdown_s > SETTLE_TICKS * 0.004]
    finally:
        session.close()
    t = np.array([s[0] for s in steps])
    c = np.array([s[1] for s in steps]).astype(int)
    d = np.diff(c, axis=0)
    rises = [t[1:][d[:, i] == 1] for i in range(4)]
    falls = [t[1:][d[:, i] == -1] for i in range(4)]
    return dict(outcomes=outcomes, rises=rises, falls=falls, tick_t=np.array(tick_t), tick_f=np.array(tick_f))


@pytest.fixture(scope="module", params=[1.1, 0.45, 0.3])
def walk(request):
    return _walk(request.param)


def _errors(w, which):
    td = [
        o.touchdown_s - w["rises"][o.foot][np.argmin(np.abs(w["rises"][o.foot] - o.touchdown_s))]
        for o in w["outcomes"][which]
    ]
    lo = [
        o.liftoff_s - w["falls"][o.foot][np.argmin(np.abs(w["falls"][o.foot] - o.liftoff_s))]
        for o in w["outcomes"][which]
    ]
    return np.abs(td), np.abs(lo)


def test_touchdown_and_liftoff_at_the_physical_contact(walk):
    oc = walk["outcomes"]["clean"]
    assert len(oc) >= 20
    td, lo = _errors(walk, "clean")
    assert np.median(td) <= 0.002 + 1e-9, f"touchdown errors (s): {np.round(td, 3)}"
    assert np.median(lo) <= 0.004 + 1e-9, f"liftoff errors (s): {np.round(lo, 3)}"
    accepted = np.mean([not o.rejected for o in oc])
    assert accepted >= 0.95, f"accepted {accepted:.3f}"


def test_with_default_noise_touchdown_stays_within_4ms(walk):
    td, _ = _errors(walk, "default")
    assert len(td) >= 20 and np.median(td) <= 0.004 + 1e-9, f"touchdown errors (s): {np.round(td, 3)}"


def test_realised_force_traction_within_15_percent_of_pybullet(walk):
    t, f = walk["tick_t"], walk["tick_f"]
    est, true = [], []
    for o in walk["outcomes"]["clean"]:
        m = (t >= o.touchdown_s - 1e-9) & (t <= o.liftoff_s + 1e-9)
        ff = f[m, o.foot]
        true.append(np.mean(np.hypot(ff[:, 0], ff[:, 1])) / (abs(np.mean(ff[:, 2])) + 1.0))
        est.append(o.realised_traction_index)
    ratio = np.nanmedian(est) / np.median(true)
    assert abs(ratio - 1.0) <= 0.15, f"realised {np.nanmedian(est):.4f} vs true {np.median(true):.4f}"


def test_session_ticks_carry_the_sensor_report():
    from envs.session import Go2Session, SessionConfig, proprio_mapping
    from envs.world.scenario import load_scenario

    with Go2Session(load_scenario("quick"), SessionConfig(camera=None, foot_sensor=FootForceSensorConfig())) as s:
        s.reset()
        ticks = [s.tick() for _ in range(40)]
    assert all(t.foot_force is not None for t in ticks)
    last = ticks[-1]
    assert last.state.stamp_s - last.foot_force.stamp_s == pytest.approx(s.control_dt_s)  # one tick late
    assert last.foot_force.contact.all() and 25 < last.foot_force.force_n.mean() < 50  # standing: ~mg/4
    m = proprio_mapping(last.state, last.foot_force)
    assert m["foot_force_stamp_s"] == last.foot_force.stamp_s and m["contact_flags"].all()
