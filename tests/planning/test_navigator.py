"""Navigator: goal checker, replan policy (keep unless >= 10 % cheaper), rotate-to-heading, failure kinds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planning.costmap import Costmap
from planning.errors import FailureKind
from planning.lattice import LatticePlanner
from planning.navigator import Navigator, NavigatorConfig, is_cheaper
from tests.helpers import unicycle


def test_reaches_the_goal_on_a_free_map_and_stops():
    cm = Costmap.from_tau(np.ones((60, 40)), (0.0, 0.0), 0.1)
    nav = Navigator(NavigatorConfig(), (4.5, 2.0, 0.0), cm)
    pose = unicycle(nav, (1.0, 2.0, 0.0))
    d, e = nav.goal_errors(pose)
    assert nav.succeeded and d <= 0.2 and e <= 0.25
    assert nav.command(99.0, pose) == (0.0, 0.0, 0.0)
    assert nav.stats.replans >= 1 and nav.stats.failed_plans == 0


def test_rotates_in_place_near_the_goal_within_the_turn_limit():
    cm = Costmap.from_tau(np.ones((60, 40)), (0.0, 0.0), 0.1)
    cfg = NavigatorConfig()
    nav = Navigator(cfg, (3.0, 2.0, 0.0), cm)
    vx, vy, wz = nav.command(0.0, (3.05, 2.0, 2.0))  # 5 cm off, heading 2 rad off
    assert (vx, vy) == (0.0, 0.0) and wz == pytest.approx(-cfg.rotate_max_wz_rad_s)
    assert nav.stats.replans == 0  # no replanning inside final_rotate_m


def test_planning_failures_carry_a_kind():
    tau = np.ones((60, 40))
    lethal = np.zeros_like(tau, dtype=bool)
    lethal[40:, :] = True  # the goal's half is a wall
    cm = Costmap.from_tau(tau, (0.0, 0.0), 0.1, lethal=lethal)
    nav = Navigator(NavigatorConfig(), (5.0, 2.0, 0.0), cm)
    assert nav.command(0.0, (1.0, 2.0, 0.0)) == (0.0, 0.0, 0.0)
    assert nav.stats.failure_counts() == {FailureKind.IN_COLLISION.value: 1}
    nav2 = Navigator(NavigatorConfig(), (50.0, 2.0, 0.0), cm)
    nav2.command(0.0, (1.0, 2.0, 0.0))
    assert nav2.stats.failures == {FailureKind.OFF_MAP: 1}


def test_a_new_path_replaces_a_valid_one_only_if_ten_percent_cheaper():
    cm = Costmap.from_tau(np.ones((100, 40)), (0.0, 0.0), 0.1)
    pose = np.array([1.0, 2.0, 0.0])
    straight = np.array([[x, 2.0, 0.0] for x in np.linspace(1.0, 9.0, 81)])
    detour = np.array([[x, 2.0 + 0.3 * math.sin(math.pi * (x - 1) / 8), 0.0] for x in np.linspace(1.0, 9.0, 81)])
    assert not is_cheaper(cm, detour, straight, pose, 0.1)  # longer: keep the old
    assert is_cheaper(cm, straight, detour, pose, 0.0)  # shorter by a little: margin 0 switches
    assert not is_cheaper(cm, straight, detour, pose, 0.1)  # ... but not by 10 %
    blocked = Costmap.from_tau(
        np.ones((100, 40)), (0.0, 0.0), 0.1, lethal=np.pad(np.ones((1, 40), bool), ((50, 49), (0, 0)))
    )
    assert is_cheaper(blocked, detour, straight, pose, 0.1)  # the old one crosses a wall: replace


def test_a_callable_costmap_is_fetched_at_every_replan():
    calls = []

    def costmap():
        calls.append(1)
        return Costmap.from_tau(np.ones((60, 40)), (0.0, 0.0), 0.1)

    nav = Navigator(NavigatorConfig(replan_hz=1.0), (4.5, 2.0, 0.0), costmap, resolution_m=0.1)
    for k in range(25):
        nav.command(0.1 * k, (1.0, 2.0, 0.0))
    assert len(calls) == 3 == nav.stats.replans  # t = 0, 1, 2 s
    with pytest.raises(ValueError, match="resolution_m"):
        Navigator(NavigatorConfig(), (1, 1, 0), costmap)
    with pytest.raises(ValueError, match="NavigatorConfig.switch_margin"):
        NavigatorConfig(switch_margin=1.5)


def test_ground_already_walked_over_does_not_invalidate_the_path():
    """Only what is left of the path, from its pose nearest the robot on, is checked (as Nav2's
    planner server checks a path): lethal ground behind the robot leaves it valid."""
    cm = Costmap.from_tau(np.ones((60, 40)), (0.0, 0.0), 0.1)
    nav = Navigator(NavigatorConfig(), (4.5, 2.0, 0.0), cm)
    nav.command(0.0, (1.0, 2.0, 0.0))
    path = nav.path
    pose = np.array([2.5, 2.0, 0.0])
    for lethal_x, invalid in (((1.2, 1.6), False), ((3.2, 3.6), True)):
        lethal = np.zeros((60, 40), bool)
        lethal[int(lethal_x[0] * 10) : int(lethal_x[1] * 10), 15:25] = True  # across the path
        nav.planner = LatticePlanner(
            Costmap.from_tau(np.ones((60, 40)), (0.0, 0.0), 0.1, lethal=lethal), nav.primitives
        )
        nav.path = path
        assert nav._path_invalid(pose) is invalid, lethal_x
