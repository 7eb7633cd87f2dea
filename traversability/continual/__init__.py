"""Continual learning with a validation gate (CL-P, Sec. III-D): learner, gate, replay memory.

May import: numpy, torch, common, traversability.contacts and traversability.learning.
"""
