"""The simulated Go2: model and kinematics, gait clock, stance QP, swing, trot controller, robot state and camera.

May import: pybullet, pinocchio, quadprog, numpy, common, envs.world. Never traversability or planning.
"""
