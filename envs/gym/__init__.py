"""Gymnasium environments (Go2Terrain-v0, Go2TerrainMap-v0) and the map-observation wrapper.

May import: gymnasium, envs.world, envs.go2, envs.session; only wrappers.py may import traversability.
"""
