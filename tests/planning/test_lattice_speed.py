"""Timing on the paper_sim oracle costmap (15 m goal, 0.1 m, 16 headings): slow, machine dependent."""

from __future__ import annotations

import statistics

import pytest

pytestmark = pytest.mark.slow


def test_paper_sim_plan_time_within_target():
    from envs.world.groundtruth import GroundTruth
    from envs.world.scenario import load_scenario
    from planning.costmap import oracle_costmap
    from planning.lattice import LatticePlanner
    from planning.primitives import generate_primitives

    scenario = load_scenario("paper_sim")
    gt = GroundTruth(scenario)
    costmap = oracle_costmap(gt.favorable_raster(0.1), gt.wall_raster(0.1), 0.1)
    planner = LatticePlanner(costmap, generate_primitives(0.1, 0.5, "diff", 16))
    planner.plan(scenario.start, scenario.goal)
    results = [planner.plan(scenario.start, scenario.goal) for _ in range(5)]
    assert all(r.found for r in results)
    assert statistics.median(r.plan_ms for r in results) <= 100.0
    poses = results[0].poses
    assert not costmap.pose_lethal(poses[:, 0], poses[:, 1], poses[:, 2]).any()
    assert (~gt.favorable_at(poses[:, 0], poses[:, 1])).mean() < 0.05  # it goes round the ice
