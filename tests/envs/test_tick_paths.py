"""The batched / plain-float paths of the control tick and the tracker equal the per-leg numpy ones.

Issue 22: each restructured piece is checked here against the formulation it replaced,
bit for bit (``np.array_equal``), on random inputs; ``test_tick_golden.py`` checks the
whole walk and tracker against a recording of the old code.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pybullet as p
import pytest

from common import fastnp
from envs.go2.gait import GaitClock, GaitConfig
from envs.go2.kinematics import Go2Kinematics, nominal_q
from envs.go2.robot import Go2Robot
from envs.go2.stance_qp import StanceQPConfig, solve_stance_forces
from envs.world.sim import SimConfig, add_flat_ground, connect
from traversability.contacts.grf import damped_grf_base, estimate_grf, estimate_grf_like, jacobian_conditioning
from traversability.contacts.proprio import ProprioSample

RNG = np.random.default_rng(22)


def test_fastnp_equals_numpy_linalg_and_raises_like_it():
    for _ in range(200):
        a = RNG.normal(size=(4, 3, 3))
        b = RNG.normal(size=(4, 3, 1))
        assert np.array_equal(fastnp.solve(a.transpose(0, 2, 1), b), np.linalg.solve(a.transpose(0, 2, 1), b))
        assert np.array_equal(fastnp.singular_values(a), np.linalg.svd(a, compute_uv=False))
        pts = RNG.normal(size=(int(RNG.integers(3, 5)), 3))
        for mine, ref in zip(fastnp.svd_full(pts), np.linalg.svd(pts, full_matrices=True)):
            assert np.array_equal(mine, ref)
    # a singular stack: numpy's warning from the gufunc, then np.linalg.solve's error, as documented
    with pytest.warns(RuntimeWarning, match="invalid value"), pytest.raises(np.linalg.LinAlgError):
        fastnp.solve(np.zeros((2, 3, 3)), np.ones((2, 3, 1)))
    x = np.ones((2, 3))
    assert fastnp.all_finite(x) and not fastnp.all_finite(np.array([1.0, np.nan]))
    with np.errstate(over="ignore"):
        assert fastnp.all_finite(np.array([1e308, 1e308]))  # the sum overflows, the values are finite
    assert np.array_equal(fastnp.solve(np.eye(2, dtype=np.float32)[None], np.ones((1, 2, 1))), np.ones((1, 2, 1)))


def test_feet_and_jacobians_equal_the_per_foot_pinocchio_calls():
    kin, ref = Go2Kinematics(), Go2Kinematics()
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for _ in range(200):
        q = nominal_q() + RNG.normal(0.0, 0.5, 12)
        pin.computeJointJacobians(ref.model, ref.data, q)
        pin.updateFramePlacements(ref.model, ref.data)
        pos = np.array([ref.data.oMf[f].translation for f in ref._foot_frames])
        jac = np.array(
            [
                pin.getFrameJacobian(ref.model, ref.data, f, lwa)[:3, 3 * i : 3 * i + 3]
                for i, f in enumerate(ref._foot_frames)
            ]
        )
        got_pos, got_jac = kin.feet_and_jacobians_base(q)
        assert np.array_equal(got_pos, pos) and np.array_equal(got_jac, jac)


def _qp_moment_rows_by_slices(n: int, r: np.ndarray) -> np.ndarray:
    """The QP matrix A as it was filled before: force rows [I I ...], moment rows by slices."""
    A = np.zeros((6, 3 * n))
    A[0:3] = np.tile(np.eye(3), n)
    A[3, 1::3], A[3, 2::3] = -r[:, 2], r[:, 1]
    A[4, 0::3], A[4, 2::3] = r[:, 2], -r[:, 0]
    A[5, 0::3], A[5, 1::3] = -r[:, 1], r[:, 0]
    return A


def test_stance_qp_matrix_and_forces_equal_the_slice_filled_version():
    import quadprog

    from envs.go2.stance_qp import _constraints, _Rows

    cfg = StanceQPConfig()
    for _ in range(300):
        stance = RNG.random(4) < 0.6
        if not stance.any():
            continue
        r = RNG.normal(0.0, 0.2, (4, 3))
        wrench = np.concatenate([RNG.normal(0, 30, 2), [RNG.normal(150, 30)], RNG.normal(0, 5, 3)])
        legs = np.flatnonzero(stance)
        A = _qp_moment_rows_by_slices(len(legs), r[legs])
        assert np.array_equal(_Rows(len(legs)).matrix(r[legs]), A)
        AS = A.T * np.asarray(cfg.weights)
        G = AS @ A
        G[np.diag_indices(3 * len(legs))] += cfg.regularisation
        C, b = _constraints(len(legs), cfg.friction, cfg.f_min_n, cfg.f_max_n)
        try:
            f = quadprog.solve_qp(G, AS @ wrench, C, b, 0)[0]
        except ValueError:
            continue  # infeasible: the fallback split, checked in test_locomotion
        expected = np.zeros((4, 3))
        expected[legs] = f.reshape(-1, 3)
        assert np.array_equal(solve_stance_forces(cfg, stance, r, wrench), expected)


def test_gait_lists_equal_the_arrays():
    clock = GaitClock(GaitConfig())
    for k in range(400):
        contact = RNG.random(4) < 0.3
        mode, td, lo = clock.advance(0.004, contact if k % 2 else contact.tolist(), walking=k < 300)
        assert (
            mode == clock.mode.tolist() and td == clock.touchdown_event.tolist() and lo == clock.liftoff_event.tolist()
        )
        assert clock.swing_progress_list() == clock.swing_progress().tolist()


def _sample(rng: np.random.Generator, **overrides) -> ProprioSample:
    quat = rng.normal(size=4)
    data = {
        "stamp_s": 1.0,
        "q": nominal_q() + rng.normal(0, 0.3, 12),
        "dq": rng.normal(size=12),
        "tau": rng.normal(0, 10, 12),
        "base_pos_odom": rng.normal(size=3),
        "base_quat_odom": quat / np.linalg.norm(quat),
        "base_lin_vel_odom": rng.normal(size=3),
        "base_ang_vel_odom": rng.normal(size=3),
        "foot_pos_odom": rng.normal(size=(4, 3)),
        "foot_jacobians_base": Go2Kinematics().feet_and_jacobians_base(nominal_q() + rng.normal(0, 0.3, 12))[1],
    }
    data.update(overrides)
    return ProprioSample.from_mapping(data)


def test_grf_fast_paths_equal_the_masked_computation():
    for _ in range(100):
        s = _sample(RNG)
        J, tau = s.foot_jacobians_base, s.tau.reshape(4, 3)
        # the formulation before: mask rows, then the damped solve through np.linalg.solve
        ok = np.all(np.isfinite(J), axis=(-2, -1)) & np.all(np.isfinite(tau), axis=-1)
        Js = np.where(ok[..., None, None], J, np.eye(3))
        ts = np.where(ok[..., None], tau, 0.0)
        x = np.linalg.solve(np.swapaxes(Js, -1, -2) @ Js + (1e-3**2) * np.eye(3), ts[..., None])
        assert np.array_equal(damped_grf_base(J, tau, 1e-3), np.where(ok[..., None], -(Js @ x)[..., 0], np.nan))
        sv = np.linalg.svd(J, compute_uv=False)
        assert np.array_equal(jacobian_conditioning(J), sv[..., -1] / sv[..., 0])
        stance = RNG.random(4) < 0.7
        force = RNG.normal(0, 50, (4, 3))
        like = estimate_grf_like(s, estimate_grf(s, stance), force)
        ref = estimate_grf(s, stance, force_base=force)
        for key in ("force_base", "force_odom", "normal_n", "tangential_odom", "kappa", "plane_normal_odom", "valid"):
            assert np.array_equal(getattr(like, key), getattr(ref, key)), key
    # a row with a missing Jacobian still gives NaN there and the same numbers elsewhere
    s = _sample(RNG)
    J = s.foot_jacobians_base.copy()
    J[2, 0, 0] = np.nan
    out = damped_grf_base(J, s.tau.reshape(4, 3))
    assert np.isnan(out[2]).all() and np.array_equal(
        out[[0, 1, 3]], damped_grf_base(s.foot_jacobians_base, s.tau.reshape(4, 3))[[0, 1, 3]]
    )


def test_proprio_sample_copies_arrays_read_only():
    q = nominal_q()
    s = _sample(RNG, q=q, contact_flags=np.array([1, 0, 1, 0]))
    assert np.array_equal(s.q, q) and s.q is not q and not s.q.flags.writeable
    assert s.contact_flags.dtype == np.bool_ and s.contact_flags.tolist() == [True, False, True, False]
    assert np.array_equal(_sample(RNG, q=q.tolist()).q, q)  # lists still convert
    with pytest.raises(ValueError, match="unknown key"):
        ProprioSample.from_mapping({**_sample(RNG).to_mapping(), "extra": 1})


def test_contact_points_are_queried_once_per_physics_state():
    cid = connect(SimConfig())
    try:
        add_flat_ground(cid, 1.0)
        robot = Go2Robot(cid)
        robot.reset(0.0, 0.0, 0.0)
        for _ in range(50):
            robot.apply_torques(np.zeros(12))
            robot.step_simulation()
        first = robot.contact_points()
        assert first is robot.contact_points()  # cached for this state
        assert first == p.getContactPoints(bodyA=robot.body_id, physicsClientId=cid)
        robot.step_simulation()
        assert robot.contact_points() == p.getContactPoints(bodyA=robot.body_id, physicsClientId=cid)
        cached = robot.contact_points()
        robot.reset(1.0, 0.0, 0.0, z=1.0)  # a reset queries again (PyBullet's own list changes at its next step)
        again = robot.contact_points()
        assert again is not cached and again == p.getContactPoints(bodyA=robot.body_id, physicsClientId=cid)
        robot.step_simulation()
        assert robot.contact_points() == ()  # in the air
    finally:
        p.disconnect(cid)


# --- issue 22, round 3 (env, walk and closed-loop speed) ------------------------------------


def test_foot_sensor_float_model_equals_the_numpy_formula():
    from envs.go2.foot_sensor import FootForceSensorConfig, _measure_floats

    def numpy_model(f, noise, cfg):  # FootForceSensor.measure before round 3
        f = np.asarray(f, dtype=float) + cfg.bias_n
        if noise is not None:
            f = f + cfg.noise_std_n * np.asarray(noise)
        if cfg.quantum_n > 0:
            f = cfg.quantum_n * np.round(f / cfg.quantum_n)
        return np.clip(f, 0.0, cfg.saturation_n)

    configs = [
        FootForceSensorConfig(),
        FootForceSensorConfig(noise_std_n=0.0),
        FootForceSensorConfig(quantum_n=0.0, bias_n=-3.0),
        FootForceSensorConfig(quantum_n=0.5, saturation_n=120.0, bias_n=1.5),
    ]
    for cfg in configs:
        for _ in range(3000):
            f = RNG.choice([0.0, 1.0, 1e3]) * RNG.normal(size=4) + RNG.choice([0.0, 40.0])
            f[RNG.integers(4)] = RNG.choice([0.0, -0.0, 0.5, 2.5, -0.5, 400.0])  # ties, zeros, the limit
            noise = RNG.normal(size=4) if cfg.noise_std_n > 0 else None
            mine = np.array(_measure_floats(f.tolist(), None if noise is None else noise.tolist(), cfg))
            assert np.array_equal(mine, numpy_model(f, noise, cfg))
    nan_in = [np.nan, 1.0, 2.0, 3.0]
    assert np.array_equal(
        _measure_floats(nan_in, None, configs[1]), numpy_model(nan_in, None, configs[1]), equal_nan=True
    )


def test_plain_float_command_clip_and_mean_equal_numpy():
    from envs.go2.locomotion import ControllerConfig

    lim = ControllerConfig().max_cmd
    for _ in range(5000):
        v = (RNG.normal(size=3) * RNG.choice([0.1, 1.0, 3.0])).tolist()
        mine = np.array([min(max(float(x), -lim[a]), lim[a]) for a, x in enumerate(v)], dtype=float)
        ref = np.array([np.clip(v[0], -lim[0], lim[0]), np.clip(v[1], -lim[1], lim[1]), np.clip(v[2], -lim[2], lim[2])])
        assert np.array_equal(mine, ref)
        g = RNG.normal(size=4) * RNG.choice([1e-3, 0.1, 10.0]) + RNG.choice([0.0, 0.3])
        g0, g1, g2, g3 = g.tolist()
        assert (((g0 + g1) + g2) + g3) / 4 == float(g.mean())


def test_ground_truth_contact_forces_equal_the_numpy_sum():
    cid = connect(SimConfig())
    add_flat_ground(cid, 0.8)
    robot = Go2Robot(cid)
    robot.reset(0.0, 0.0, 0.0)
    checked = 0
    for k in range(200):
        robot.apply_torques(RNG.normal(size=12) * 5.0)
        robot.step_simulation()
        if k % 4:
            continue
        forces = np.zeros((4, 3))  # the formulation before round 3
        for c in robot.contact_points():
            leg = robot._foot_link_to_leg.get(c[3])
            if leg is None or c[2] == robot.body_id:
                continue
            forces[leg] += c[9] * np.asarray(c[7]) + c[10] * np.asarray(c[11]) + c[12] * np.asarray(c[13])
            checked += 1
        mine, flags, bodies = robot.contact_forces_ground_truth()
        assert np.array_equal(mine, forces) and flags.dtype == bool and bodies.dtype.kind == "i"
    p.disconnect(cid)
    assert checked > 20


def test_sample_rotation_is_cached_and_equals_the_quaternion_matrix():
    from traversability.contacts.proprio import quat_xyzw_to_matrix

    q = RNG.normal(size=4)
    sample = ProprioSample(
        0.0, np.zeros(12), np.zeros(12), np.zeros(12), np.zeros(3), q, np.zeros(3), np.zeros(3), np.zeros((4, 3)),
        np.zeros((4, 3, 3)),
    )  # fmt: skip
    R = sample.base_rot_odom()
    assert R is sample.base_rot_odom() and not R.flags.writeable
    assert np.array_equal(R, quat_xyzw_to_matrix(q))


def test_ground_truth_point_lookups_equal_the_array_path():
    from envs.world.scenario import load_scenario
    from envs.world.terrain import build_world

    scenario = load_scenario("paper_sim")
    world = build_world(scenario)
    gt = world.ground_truth
    sx, sy = scenario.size
    pts = np.column_stack([RNG.uniform(-1.0, sx + 1.0, 4000), RNG.uniform(-1.0, sy + 1.0, 4000)])
    pts[:50] = np.round(pts[:50] / gt.cell_x) * gt.cell_x  # on cell edges
    arr = gt.surface_index_at(pts[:, 0], pts[:, 1])
    fav = gt.favorable_at(pts[:, 0], pts[:, 1])
    for (x, y), a, f in zip(pts.tolist(), arr, fav):
        assert gt.surface_index_at(x, y) == a and gt.favorable_at(x, y) == bool(f)
        assert gt.surface_index_at(np.float64(x), np.float64(y)) == a  # numpy scalars: the array path
    world.close()


def test_norm_rewrites_equal_np_linalg_norm():
    for _ in range(3000):
        t = RNG.normal(size=(4, 3)) * RNG.choice([1e-3, 1.0, 1e3])
        assert np.array_equal(np.sqrt(np.add.reduce(t * t, axis=-1)), np.linalg.norm(t, axis=-1))
        v = t[0]
        assert np.array_equal(v / math.sqrt(v.dot(v)), v / np.linalg.norm(v))
