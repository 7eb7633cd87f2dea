"""Defaults that more than one package's configuration shares: each value is written once, here.

``LETHAL_TAU``: tau strictly below this is lethal, both in the planning costmap and in the
map's Nav2 export (``occupied_thresh = 1 - LETHAL_TAU``). ``MAP_RESOLUTION_M``: the cell size
of the traversability map, the global map and the planning costmap built from it.
"""

LETHAL_TAU = 0.05
MAP_RESOLUTION_M = 0.1
