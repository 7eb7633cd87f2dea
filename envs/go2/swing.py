"""Swing feet: Raibert-style landing points and a smooth swing curve (one leg at a time).

World frame, metres and seconds. The horizontal path follows a minimum-jerk profile
s(u) = 10u^3 - 15u^4 + 6u^5 from the liftoff point to the landing point; the height adds
a bump 64 u^3 (1 - u)^3 (zero slope at both ends, 1 at u = 1/2) scaled so the apex is
``height`` above the higher end point. Plain Python floats: the controller calls these
for two or three legs per tick, where numpy's per-call overhead would dominate.
"""

from __future__ import annotations

from typing import Sequence


def raibert_landing_xy(
    hip_xy: Sequence[float],
    v_hip_xy: Sequence[float],
    v_hip_des_xy: Sequence[float],
    time_to_touchdown_s: float,
    stance_s: float,
    gain_s: float,
    max_offset_m: float,
) -> tuple[float, float]:
    """Landing point (x, y), world: the hip where it will be at touchdown, plus
    v T_stance / 2 + k (v - v_des), that offset clipped to +-``max_offset_m`` per axis.

    hip_xy: nominal foot point under the hip now, m; v_hip_xy, v_hip_des_xy: its measured
    and desired horizontal velocity, m/s; gain_s: k, s.
    """
    t = max(time_to_touchdown_s, 0.0)
    out = []
    for a in range(2):
        v = v_hip_xy[a]
        off = v * stance_s * 0.5 + gain_s * (v - v_hip_des_xy[a])
        off = min(max(off, -max_offset_m), max_offset_m)
        out.append(hip_xy[a] + v * t + off)
    return out[0], out[1]


def swing_point(
    u: float, start: Sequence[float], end: Sequence[float], height_m: float, duration_s: float
) -> tuple[list[float], list[float]]:
    """Position and velocity (world, m and m/s) at swing progress ``u`` in [0, 1].

    start, end: (x, y, z) liftoff and landing points; height_m: apex above the higher end
    point; duration_s: swing duration, for the velocity.
    """
    if duration_s <= 0:
        raise ValueError(f"duration_s must be > 0, got {duration_s}")
    u = min(max(float(u), 0.0), 1.0)
    w = u * (1.0 - u)
    s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u))
    ds = 30.0 * w * w / duration_s
    apex = max(start[2], end[2]) + height_m - 0.5 * (start[2] + end[2])
    bump = 64.0 * w * w * w
    dbump = 192.0 * w * w * (1.0 - 2.0 * u) / duration_s
    pos = [start[a] + (end[a] - start[a]) * s for a in range(3)]
    vel = [(end[a] - start[a]) * ds for a in range(3)]
    pos[2] += apex * bump
    vel[2] += apex * dbump
    return pos, vel
