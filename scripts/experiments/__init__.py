"""Experiment code of the paper's studies (stream study and its report, synthetic streams, map metrics).

Not library code: it composes traversability/ (and reads envs/ ground truth through scripts); only
scripts/ imports it.
"""
