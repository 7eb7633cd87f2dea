"""The simulated world: PyBullet setup, scenario files, terrain, textures, ground truth, exploration routes.

May import: pybullet, numpy, opencv, common. Never traversability or planning.
"""
