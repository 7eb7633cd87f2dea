"""Ground-truth rasters cover the world with the global map's cells, also when a size is not a whole number of cells."""

from __future__ import annotations

import pytest
import yaml

from envs.world.groundtruth import GroundTruth
from envs.world.scenario import parse_scenario
from traversability.mapping.global_map import GlobalTraversabilityMap


@pytest.mark.parametrize(
    "size", [(8.0, 6.0), (7.94, 6.01), (8.26, 6.04)]
)  # whole cells, 79.4 x 60.1 cells, 82.6 x 60.4
def test_rasters_have_the_global_maps_shape(size):
    data = yaml.safe_load(
        """
name: odd
size: [8.0, 6.0]
default_surface: floor
surfaces:
  floor: {friction: 1.1, favorable: true,  texture: {kind: tiles, seed: 1}}
  ice:   {friction: 0.3, favorable: false, texture: {kind: noise, seed: 2}}
patches:
  - {surface: ice, rect: [3.0, 1.8, 5.0, 4.6]}
start: [1.0, 3.0, 0.0]
goal:  [7.0, 3.0, 0.0]
"""
    )
    data["size"] = list(size)
    scenario = parse_scenario(data)
    gt = GroundTruth(scenario)
    shape = GlobalTraversabilityMap((0.0, 0.0), scenario.size, 0.1).tau().shape
    assert gt.favorable_raster(0.1).shape == shape
    assert gt.wall_raster(0.1).shape == shape
    assert gt.height_raster(0.1).shape == shape
    # the last, partial column samples the world's edge: the patch-free floor
    assert gt.favorable_raster(0.1)[-1].all()
