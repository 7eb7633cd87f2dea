"""Contact outcomes from proprioception (paper Sec. III-A): samples, GRF, the contact tracker, the five indicators.

May import: numpy, common. Imports no other traversability subpackage.
"""
