"""Sampling baselines (BIT*, RRT*, AORRTC) on the same costmap as the lattice."""

from __future__ import annotations

import numpy as np
import pytest

from planning.costmap import Costmap
from planning.lattice import PlanningError
from planning.sampling import SamplingConfig, SamplingPlanner


@pytest.fixture(scope="module")
def wall_map() -> Costmap:
    tau = np.ones((80, 50))
    tau[35:45, :35] = 0.0  # a lethal wall with a way round at the top
    return Costmap.from_tau(tau, (0.0, 0.0), 0.1)


@pytest.mark.parametrize("name", ["bitstar", "rrtstar", "aorrtc"])
def test_planners_find_collision_free_paths(wall_map, name):
    space = "reeds_shepp" if name == "aorrtc" else "dubins"
    cfg = SamplingConfig(planner=name, time_limit_s=0.4, state_space=space)
    r = SamplingPlanner(wall_map, cfg).plan((1.0, 1.0, 0.0), (7.0, 1.0, 0.0))
    assert r.found, r.reason
    assert not np.any(wall_map.pose_lethal(r.poses[:, 0], r.poses[:, 1], r.poses[:, 2]))
    assert np.hypot(*(r.poses[-1, :2] - [7.0, 1.0])) <= 0.3
    assert r.poses[:, 1].max() > 3.5  # went round the wall
    assert r.cost >= r.length_m - 1e-6  # objective = length + cost integral


def test_bad_config_and_request():
    with pytest.raises(ValueError, match="planner"):
        SamplingConfig(planner="prm")
    with pytest.raises(ValueError, match="symmetric"):
        SamplingConfig(planner="aorrtc", state_space="dubins")
    cm = Costmap.from_tau(np.ones((20, 20)), (0, 0), 0.1)
    with pytest.raises(PlanningError, match="off the map"):
        SamplingPlanner(cm, SamplingConfig(time_limit_s=0.1)).plan((5.0, 1.0, 0.0), (1.0, 1.0, 0.0))
