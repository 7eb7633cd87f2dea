"""The exploration route covers every surface; the follower gets a unicycle to its waypoints."""

from __future__ import annotations

import math
from collections import Counter

from envs.world.exploration import ExplorationRoute, WaypointFollower
from envs.world.groundtruth import GroundTruth
from envs.world.scenario import load_scenario


def _drive(gt, seed, steps=6000, dt=0.1):
    f = WaypointFollower(ExplorationRoute(gt, seed))
    x, y, yaw = gt.scenario.start
    seen = Counter()
    for _ in range(steps):
        vx, vy, wz = f.command(x, y, yaw)
        x += vx * math.cos(yaw) * dt
        y += vx * math.sin(yaw) * dt
        yaw += wz * dt
        assert 0.0 < x < gt.scenario.size[0] and 0.0 < y < gt.scenario.size[1]
        seen[gt.surface_at(x, y)] += 1
    return f.reached, seen


def test_route_visits_every_surface_of_each_builtin():
    for name in ("paper_sim", "quick", "stream"):
        gt = GroundTruth(load_scenario(name))
        reached, seen = _drive(gt, seed=1)
        assert reached >= 5
        assert set(seen) == set(gt.surface_names), name
        assert min(seen.values()) > 0.05 * sum(seen.values()), (name, seen)


def test_route_is_seeded():
    gt = GroundTruth(load_scenario("paper_sim"))
    a = [ExplorationRoute(gt, 3).next_waypoint().tolist() for _ in range(1)]
    r1, r2 = ExplorationRoute(gt, 3), ExplorationRoute(gt, 3)
    assert [r1.next_waypoint().tolist() for _ in range(8)] == [r2.next_waypoint().tolist() for _ in range(8)]
    assert a != [ExplorationRoute(gt, 4).next_waypoint().tolist()]
