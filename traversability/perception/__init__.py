"""What the camera saw before touchdown (Sec. III-B): backbones and feature grids, patch footprints, association.

May import: numpy, opencv, torch/transformers (DINOv3 only), common, traversability.contacts.
"""
