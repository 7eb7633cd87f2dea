"""`go2trav walk`'s ground-truth check of the contact tracker: the simulator's contact forces
and flags and the stance QP's forces per control tick (:class:`_TruthLog`), and the per-surface
summary that sets them beside the tracker's stances (slip, indicators, the traction index of
Eq. (paper_traction_index) four ways, touchdown and liftoff lags). Validation only: nothing here
reaches the tracker.
"""

from __future__ import annotations

import numpy as np

from traversability.contacts.tracker import summarize_outcomes


class _TruthLog:
    """Per control tick: the simulator's contact forces and flags and the stance QP's forces.

    Validation only (nothing here reaches the tracker). ``gap`` marks a reset (a fall), so
    no contact event is matched across it.
    """

    def __init__(self) -> None:
        self.t: list[float] = []
        self.force: list = []  # (4, 3) world force on each foot, N
        self.contact: list = []  # (4,) bool
        self.qp: list = []  # (4, 3) QP force on each foot (world), N

    def add(self, t: float, force, contact, qp) -> None:
        self.t.append(t)
        self.force.append(force)
        self.contact.append(contact)
        self.qp.append(qp.copy())

    def gap(self) -> None:
        if self.contact:
            self.contact[-1] = self.contact[-1] & False

    def arrays(self):
        return np.asarray(self.t), np.asarray(self.force), np.asarray(self.contact), np.asarray(self.qp)


def traction_index(fn, ft, eps_f_n: float = 1.0) -> float:
    """mean ||F_t|| / (|mean F_n| + eps_F), Eq. (paper_traction_index), of per-sample forces."""
    return float(np.mean(ft) / (abs(np.mean(fn)) + eps_f_n))


def _surface_summary(outcomes: list, truth: "_TruthLog") -> dict:
    """Slip, indicators, traction table and simulator figures over the tracker's stances."""
    t, force, contact, qp = truth.arrays()
    c = contact.astype(int)
    rises = [t[1:][np.diff(c[:, i]) == 1] for i in range(4)]  # first tick in contact
    falls = [t[1:][np.diff(c[:, i]) == -1] for i in range(4)]  # first tick out of contact
    tr = {"tracker": [], "realised_force": [], "qp_command": [], "pybullet_truth": []}
    td_lag, lo_lag, gt_fn = [], [], []
    for o in outcomes:
        m = (t >= o.touchdown_s - 1e-9) & (t <= o.liftoff_s + 1e-9)
        if not m.any():
            continue
        f, q = force[m, o.foot], qp[m, o.foot]
        tr["tracker"].append(o.traction_index)
        tr["realised_force"].append(o.realised_traction_index)
        tr["qp_command"].append(traction_index(q[:, 2], np.hypot(q[:, 0], q[:, 1])))
        tr["pybullet_truth"].append(traction_index(f[:, 2], np.hypot(f[:, 0], f[:, 1])))
        gt_fn.append(float(f[:, 2].mean()))
        if rises[o.foot].size:
            td_lag.append(float(o.touchdown_s - rises[o.foot][np.argmin(np.abs(rises[o.foot] - o.touchdown_s))]))
        if falls[o.foot].size:
            lo_lag.append(float(o.liftoff_s - falls[o.foot][np.argmin(np.abs(falls[o.foot] - o.liftoff_s))]))
    slips = [o.planar_slip_m for o in outcomes if not o.rejected]
    return {
        "touchdowns": len(outcomes),
        "planar_slip_m": _stats(slips),
        "indicators": summarize_outcomes(outcomes),
        "traction_index": {k: _stats([x for x in v if np.isfinite(x)]) for k, v in tr.items()},
        "ground_truth": {
            "touchdown_lag_s": _stats(td_lag),
            "liftoff_lag_s": _stats(lo_lag),
            "mean_normal_grf_n": _stats(gt_fn),
        },
    }


def _stats(values: list[float]) -> dict[str, float]:
    if not values:
        return {"median": float("nan"), "p90": float("nan")}
    return {"median": float(np.median(values)), "p90": float(np.percentile(values, 90))}
