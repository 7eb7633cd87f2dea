"""The evidential regressor (Sec. III-C): datasets, model, offline training, scoring and prediction metrics.

May import: numpy, torch, common, traversability.contacts, traversability.perception.
"""
