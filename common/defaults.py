"""Defaults that more than one package's configuration shares: each value is written once, here.

``LETHAL_TAU``: tau strictly below this is lethal, both in the planning costmap and in the
map's Nav2 export (``occupied_thresh = 1 - LETHAL_TAU``). ``MAP_RESOLUTION_M``: the cell size
of the traversability map, the global map and the planning costmap built from it.

``WALK_SPEED_M_S``: the speed the robot walks at wherever it learns or is tested: the route
speed of every acquisition (``collect``, ``map``, the stream recordings) and the top speed of
the trials' path follower. The five contact outcomes depend on the gait as well as on the
terrain, and the regressor sees only the image, so a robot that learned at one speed and
navigates at another meets a shift on *every* surface. Measured with the paper_sim model
(``collect`` 10 min at 0.5 m/s) on one clp trial's floor contacts, median residual in
target stds (slip, GRF, traction, CoT, loading rate): +0.41 / -0.36 / +0.52 / +0.29 / +0.02
with the follower at 0.6 m/s, +0.07 / -0.26 / +0.04 / +0.12 / +0.29 at 0.5 m/s. At 0.6 m/s a
continual candidate that learns from the trial's floor contacts raises the held-out anchor
NLL by 2.6 %; at 0.5 m/s by 0.3 % (README, "Navigation after adaptation").
"""

LETHAL_TAU = 0.05
MAP_RESOLUTION_M = 0.1
WALK_SPEED_M_S = 0.5
