"""The traversability grid map (Sec. III-E): robot-centred layers and tau fusion, global map, Nav2 export.

May import: numpy, common, traversability.contacts (indicator names, weights), traversability.perception
(the patch footprints a frame is rasterised through).
"""
