"""The traversability grid map (Sec. III-D): robot-centred layers and tau fusion, global map, Nav2 export.

May import: numpy, common, traversability.contacts (indicator names, weights).
"""
