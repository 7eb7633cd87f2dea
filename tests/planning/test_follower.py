"""Regulated pure pursuit: a unicycle following a curved path stops within 0.2 m and 0.25 rad."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.follower import FollowerConfig, RegulatedPurePursuit


def curved_path() -> np.ndarray:
    """An S-bend: 3 m straight, a left arc of radius 1.5 m through 90 deg, then a right arc back."""
    pts = [(x, 0.0, 0.0) for x in np.arange(0, 3.0, 0.05)]
    r = 1.5
    for t in np.linspace(0, math.pi / 2, 40):
        pts.append((3.0 + r * math.sin(t), r * (1 - math.cos(t)), t))
    cx, cy = 3.0 + r + r, r
    for t in np.linspace(0, math.pi / 2, 40)[1:]:
        pts.append((cx - r * math.cos(t), cy + r * math.sin(t), math.pi / 2 - t))
    return np.array(pts)


def drive(follower, path, pose, dt=0.05, steps=2000, vy_allowed=False):
    pose = np.array(pose, dtype=float)
    trace = [pose.copy()]
    for _ in range(steps):
        vx, vy, wz = follower.command(pose, path)
        cfg = follower.config
        assert abs(vx) <= cfg.max_vx_m_s + 1e-9 and abs(vy) <= cfg.max_vy_m_s + 1e-9
        assert abs(wz) <= cfg.max_wz_rad_s + 1e-9
        if not vy_allowed:
            assert vy == 0.0
        c, s = math.cos(pose[2]), math.sin(pose[2])
        pose[0] += (c * vx - s * vy) * dt
        pose[1] += (s * vx + c * vy) * dt
        pose[2] = math.atan2(math.sin(pose[2] + wz * dt), math.cos(pose[2] + wz * dt))
        trace.append(pose.copy())
        if (vx, vy, wz) == (0.0, 0.0, 0.0):
            break
    return pose, np.array(trace)


@pytest.mark.parametrize("start", [(0.0, 0.0, 0.0), (0.2, -0.3, 0.6), (-0.3, 0.2, -0.5)])
def test_unicycle_reaches_goal_of_curved_path(start):
    path = curved_path()
    f = RegulatedPurePursuit(FollowerConfig())
    pose, trace = drive(f, path, start)
    goal = path[-1]
    assert math.hypot(*(pose[:2] - goal[:2])) <= 0.2
    assert abs(math.remainder(pose[2] - goal[2], 2 * math.pi)) <= 0.25
    assert f.goal_reached(pose, goal)
    # it stayed near the path on the way
    d = np.min(np.hypot(trace[:, None, 0] - path[None, :, 0], trace[:, None, 1] - path[None, :, 1]), axis=1)
    assert d.max() < 0.6


def test_final_in_place_yaw_alignment():
    path = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 1.2]])  # goal yaw differs from approach
    f = RegulatedPurePursuit()
    pose, trace = drive(f, path, (0.0, 0.0, 0.0))
    assert math.hypot(pose[0] - 1.0, pose[1]) <= 0.2 and abs(pose[2] - 1.2) <= 0.25
    near = trace[np.hypot(trace[:, 0] - 1.0, trace[:, 1]) <= f.config.goal_tolerance_m]
    assert np.ptp(near[:, 0]) < 1e-9 or len(near) <= 2 or np.ptp(near[1:, 0]) < 1e-9  # turns in place at the end


def test_slows_on_curvature_and_near_goal():
    f = RegulatedPurePursuit()
    straight = np.column_stack([np.linspace(0, 5, 101), np.zeros(101), np.zeros(101)])
    vx_far, _, _ = f.command((0.0, 0.0, 0.0), straight)
    vx_near, _, _ = f.command((4.7, 0.0, 0.0), straight)
    t = np.linspace(0, math.pi, 60)
    tight = np.column_stack([0.5 * np.sin(t), 0.5 * (1 - np.cos(t)), t])
    vx_curve, _, wz_curve = f.command((0.0, 0.0, 0.0), tight)
    assert vx_far == pytest.approx(f.config.max_vx_m_s)
    assert vx_near < 0.5 * vx_far and vx_curve < 0.8 * vx_far and wz_curve > 0


def test_lateral_mode_and_input_errors():
    f = RegulatedPurePursuit(FollowerConfig(use_lateral=True))
    path = np.column_stack([np.linspace(0, 2, 41), np.full(41, 0.3), np.zeros(41)])
    pose, _ = drive(f, path, (0.0, 0.0, 0.0), vy_allowed=True)
    assert math.hypot(pose[0] - 2.0, pose[1] - 0.3) <= 0.2
    with pytest.raises(ValueError, match="pose"):
        f.command((0.0, 0.0), path)
    with pytest.raises(ValueError, match="path"):
        f.command((0.0, 0.0, 0.0), np.zeros((0, 3)))
    with pytest.raises(ValueError, match="unknown key"):
        FollowerConfig.from_dict({"max_speed": 1.0})


def test_follows_a_lattice_path_to_its_goal():
    from planning.costmap import Costmap
    from planning.lattice import LatticePlanner
    from planning.primitives import generate_primitives

    tau = np.ones((80, 60))
    tau[35:45, :40] = 0.0
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    r = LatticePlanner(cm, generate_primitives(0.1, 0.5, "diff", 16)).plan((1.0, 1.0, 0.0), (7.0, 1.0, -1.0))
    assert r.found
    pose, trace = drive(RegulatedPurePursuit(), r.poses, (1.0, 1.0, 0.0), steps=3000)
    assert math.hypot(*(pose[:2] - [7.0, 1.0])) <= 0.2
    assert abs(math.remainder(pose[2] + 1.0, 2 * math.pi)) <= 0.25
    assert not cm.lethal[cm.world_to_cell(trace[:, 0], trace[:, 1])].any()  # the centre never crossed the wall
