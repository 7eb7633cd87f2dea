"""Planning on traversability: costmap from tau, a SMAC-style state-lattice planner on OMPL,
sampling baselines (BIT*, RRT*, AORRTC) and a regulated pure-pursuit follower.

Never imports pybullet, gymnasium, envs or torch; works on numpy arrays and small dataclasses.

Modules: :mod:`planning.costmap`, :mod:`planning.primitives`, :mod:`planning.heuristics`,
:mod:`planning.lattice`, :mod:`planning.sampling`, :mod:`planning.follower`,
:mod:`planning.evaluate`.
"""
