"""The one angle wrap of the project."""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """Wrap an angle (rad; a float or a numpy array) into [-pi, pi).

    ``(a + pi) mod 2 pi - pi``; a Python float stays a Python float, an array stays an array.
    """
    if isinstance(a, np.ndarray):
        return (a + np.pi) % (2 * np.pi) - np.pi
    return (a + math.pi) % (2 * math.pi) - math.pi
