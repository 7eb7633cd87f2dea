"""Synthetic proprioceptive streams for the contact-tracker tests: samples whose torques hold a
given force through a fixed leg Jacobian, one-foot stance streams, and a runner."""

from __future__ import annotations

import numpy as np

from traversability.contacts.proprio import ProprioSample
from traversability.contacts.tracker import ContactTrackerConfig

DT = 0.002
G = 9.81
J_LEG = np.array([[0.0, -0.19, -0.10], [0.32, 0.0, 0.0], [0.03, 0.05, 0.17]])
FEET_XY = np.array([[0.19, 0.14], [0.19, -0.14], [-0.19, 0.14], [-0.19, -0.14]])
#: plain force hysteresis: the light-contact gate off
FORCE_ONLY = ContactTrackerConfig(still_foot_speed_m_per_s=0.0, contact_height_band_m=0.0)


def sample_at(t, force_odom, foot_pos=None, flags=None, dq=1.0, vel=(0.3, 0.0, 0.0)):
    """Identity base orientation; torques that hold ``force_odom`` (4, 3): tau = -J^T F."""
    J = np.repeat(J_LEG[None], 4, axis=0)
    tau = -np.einsum("lij,li->lj", J, np.asarray(force_odom, float)).reshape(12)
    if foot_pos is None:
        foot_pos = np.c_[FEET_XY, np.zeros(4)]
    return ProprioSample(
        stamp_s=t,
        q=np.zeros(12),
        dq=np.full(12, dq),
        tau=tau,
        base_pos_odom=[0, 0, 0.3],
        base_quat_odom=[0, 0, 0, 1],
        base_lin_vel_odom=vel,
        base_ang_vel_odom=np.zeros(3),
        foot_pos_odom=foot_pos,
        foot_jacobians_base=J,
        contact_flags=flags,
    )


def trapezoid_n(t, t_up=0.1, t_down=0.301, rate=4000.0, low=2.0, high=80.0):
    """Normal force of one stance: ramps at ``rate`` N/s from ``low`` to ``high`` and back."""
    return np.clip(np.minimum(low + rate * (t - t_up), low + rate * (t_down - t)), low, high)


def run(tracker, samples):
    """Feed samples; return [(stamp of the sample that emitted it, outcome)]."""
    out = []
    for s in samples:
        out += [(s.stamp_s, o) for o in tracker.update(s)]
    return out


def one_foot_stream(fn_of_t, t_end=0.45, slide_m_per_s=0.05, traction=0.3, flags_of_t=None):
    samples = []
    for t in np.arange(0.0, t_end, DT):
        fn = float(fn_of_t(t))
        F = np.tile([0.0, 0.0, 2.0], (4, 1))
        F[0] = [traction * fn, 0.0, fn]
        pos = np.c_[FEET_XY, np.zeros(4)]
        pos[0, 0] += slide_m_per_s * t
        flags = None if flags_of_t is None else np.array([flags_of_t(t), False, False, False])
        samples.append(sample_at(t, F, pos, flags))
    return samples
