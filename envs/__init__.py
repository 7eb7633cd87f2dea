"""Simulation side: PyBullet world, Go2, gait controller, camera and the Gymnasium envs.

Importing the package registers ``Go2Terrain-v0`` and ``Go2TerrainMap-v0`` with Gymnasium
through entry-point strings, so nothing heavy (pybullet, torch) is imported here.
"""

from gymnasium.envs.registration import register, registry

if "Go2Terrain-v0" not in registry:
    register(id="Go2Terrain-v0", entry_point="envs.gym.go2_env:Go2TerrainEnv", max_episode_steps=1800)
if "Go2TerrainMap-v0" not in registry:
    register(id="Go2TerrainMap-v0", entry_point="envs.gym.wrappers:make_map_env", max_episode_steps=1800)
