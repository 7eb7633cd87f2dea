"""Recoveries: a learned-lethal start or goal is planned from the nearest free pose; clear, back up, spin in order."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.costmap import Costmap
from planning.errors import FailureKind
from planning.navigator import Navigator, NavigatorConfig
from planning.recovery import RecoveryConfig, nearest_free_pose, segment
from tests.helpers import unicycle


def _learned_lethal_start():
    tau = np.ones((80, 40))
    tau[5:25, 10:30] = 0.0  # learned-lethal (tau below lethal_tau) under and around the start (1.5, 2.0)
    return Costmap.from_tau(tau, (0.0, 0.0), 0.1)


def test_soften_frees_learned_lethal_cells_only():
    tau = np.ones((20, 20))
    tau[5:10, 5:10] = 0.0
    wall = np.zeros((20, 20), bool)
    wall[12:14, :] = True
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1, lethal=wall)
    assert cm.soft_lethal.sum() == 25 and cm.hard_lethal.sum() == 40
    soft = cm.soften(np.ones((20, 20), bool))
    assert not soft.lethal[5:10, 5:10].any() and np.all(soft.cost[5:10, 5:10] == 1.0)
    assert soft.lethal[12:14].all()  # walls are never softened
    assert cm.soften(np.zeros((20, 20), bool)) is cm


def test_a_start_on_learned_lethal_cells_plans_from_the_nearest_free_pose_and_counts_it():
    cm = _learned_lethal_start()
    start, goal = (1.5, 2.0, 0.0), (6.5, 2.0, 0.0)
    assert cm.pose_lethal(*start)
    nav = Navigator(NavigatorConfig(), goal, cm)
    pose = unicycle(nav, start)
    assert nav.succeeded and nav.goal_errors(pose)[0] <= 0.2
    assert nav.stats.failed_plans == 0
    assert nav.stats.recovery_counts()["start_relocated"] >= 1
    free = nearest_free_pose(cm, start, 2.0, nav.primitives.heading_angles)
    assert free is not None and not cm.pose_lethal(*free)
    assert math.hypot(free[0] - start[0], free[1] - start[1]) <= 2.0


def test_without_relocation_the_same_start_fails_in_collision():
    cfg = NavigatorConfig(recovery=RecoveryConfig(relocate=False, behaviours=()))
    nav = Navigator(cfg, (6.5, 2.0, 0.0), _learned_lethal_start())
    for k in range(30):
        nav.command(0.1 * k, (1.5, 2.0, 0.0))
    assert nav.path is None
    assert nav.stats.failures == {FailureKind.IN_COLLISION: 3}  # once per replan period, not per tick
    assert nav.stats.recovery_counts() == {}


def test_a_goal_on_learned_lethal_cells_is_planned_to_its_nearest_free_pose():
    tau = np.ones((80, 40))
    tau[55:75, 10:30] = 0.0
    nav = Navigator(NavigatorConfig(), (6.5, 2.0, 0.0), Costmap.from_tau(tau, (0.0, 0.0), 0.1))
    pose = unicycle(nav, (1.0, 2.0, 0.0))
    assert nav.succeeded and nav.goal_errors(pose)[0] <= 0.2
    assert nav.stats.recovery_counts().get("goal_relocated", 0) >= 1 and nav.stats.failed_plans == 0


def test_clearing_around_the_robot_recovers_from_a_learned_ring():
    tau = np.ones((80, 60))
    cm0 = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    d = np.hypot(*np.meshgrid(np.arange(80) * 0.1 + 0.05 - 2.0, np.arange(60) * 0.1 + 0.05 - 3.0, indexing="ij"))
    tau[(d > 0.9) & (d < 1.2)] = 0.0  # a learned-lethal ring 1 m around the robot: no path out
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1)
    assert not cm.pose_lethal(2.0, 3.0, 0.0) and cm0.cost.shape == cm.cost.shape
    nav = Navigator(NavigatorConfig(), (6.0, 3.0, 0.0), cm)
    pose = unicycle(nav, (2.0, 3.0, 0.0))
    counts = nav.stats.recovery_counts()
    assert nav.succeeded and nav.goal_errors(pose)[0] <= 0.2
    assert counts.get("clear_around_robot") == 1 and "back_up" not in counts
    assert nav.stats.failures == {FailureKind.NOT_FOUND: 1}


def test_behaviours_run_in_order_and_each_is_counted():
    tau = np.ones((80, 60))
    wall = np.zeros_like(tau, bool)
    wall[50:52, :] = True  # a wall no recovery may clear: every plan fails
    nav = Navigator(NavigatorConfig(), (6.5, 3.0, 0.0), Costmap.from_tau(tau, (0.0, 0.0), 0.1, lethal=wall))
    seen = []
    pose = np.array([2.0, 3.0, 0.0])
    for k in range(200):
        vx, _, wz = nav.command(0.1 * k, pose)
        seen.append(dict(nav.stats.recovery_counts()))
        pose = pose + 0.1 * np.array([math.cos(pose[2]) * vx, math.sin(pose[2]) * vx, wz])
    kinds = ("clear_around_robot", "back_up", "spin", "clear_costmap")
    first = [next(i for i, c in enumerate(seen) if c.get(kind)) for kind in kinds]
    assert first == sorted(first) and len(set(first)) == 4
    assert seen[-1]["clear_around_robot"] >= 2  # the sequence starts again once exhausted
    assert nav.stats.failures[FailureKind.NOT_FOUND] >= 4 and not nav.succeeded


def test_clearing_the_whole_costmap_crosses_a_learned_wall_out_of_reach():
    tau = np.ones((80, 40))
    tau[40:43, :] = 0.0  # a learned-lethal band across the world, 2 m ahead: no route around it
    nav = Navigator(NavigatorConfig(), (6.5, 2.0, 0.0), Costmap.from_tau(tau, (0.0, 0.0), 0.1))
    pose = unicycle(nav, (1.0, 2.0, 0.0), steps=900)
    counts = nav.stats.recovery_counts()
    assert nav.succeeded and nav.goal_errors(pose)[0] <= 0.2
    assert counts["clear_costmap"] >= 1 and counts["clear_around_robot"] >= 1
    assert nav.stats.failures.get(FailureKind.NOT_FOUND, 0) >= 4  # the first three behaviours did not help


def test_recovery_config_is_checked():
    with pytest.raises(ValueError, match="RecoveryConfig.behaviours"):
        RecoveryConfig(behaviours=("dance",))
    with pytest.raises(ValueError, match="RecoveryConfig.relocate_max_m"):
        RecoveryConfig(relocate_max_m=0)
    s = segment((0.0, 0.0, 1.0), (1.0, 0.0, 2.0), 0.05)
    assert len(s) == 21 and s[0, 2] == 1.0 and s[-1, 2] == 2.0 and s[5, 2] == 0.0
