"""The contact tracker's state and per-sample path as numba kernels (``GrfConfig.backend: compiled``).

:class:`~traversability.contacts.tracker.ContactTracker` runs its samples through this path when
its GRF estimate is the compiled one and no realised force is asked for (the realised-force
option keeps the Python path, whose RNEA call is pinocchio's). The kernels
(:mod:`traversability.contacts.tracker_kernels`) hold the
samples waiting for their flags and for the bounce look-ahead in a ring of arrays, and each
foot's stance rows in one array, and do in one call per sample what the Python path does with
its queues: give every sample the flags of its instant, debounce them, fit the support plane to
the resolved stance, estimate the forces (the same compiled kernel) and extend, open and close
the stances. The torque rule for samples without flags stays in Python (it is the fallback),
with the same compiled estimate. The numbers are those of the Python path with the compiled
estimate, bit for bit (``tests/traversability/test_tracker_compiled.py``); the outcomes are
built from the closed stance rows by the same :func:`~traversability.contacts.outcome.outcome_from_stance`.
"""

from __future__ import annotations

import functools
import math
import time
from typing import TYPE_CHECKING

import numpy as np

from traversability.contacts.grf import GrfConfig, _cos_max, estimate_grf
from traversability.contacts.outcome import _WINDOW_TOL_S, ContactOutcome, _record_from_rows, outcome_from_stance
from traversability.contacts.proprio import ProprioSample, warmup_sample

if TYPE_CHECKING:
    from traversability.contacts.config import ContactTrackerConfig
    from traversability.contacts.grf import GrfEstimate

#: first ring and row capacities (both double when a sample would not fit)
_QUEUE_SLOTS = 16
_ROW_SLOTS = 256


def _tracker_kernels():
    """:mod:`traversability.contacts.tracker_kernels`, imported (numba) when a compiled path is built."""
    from traversability.contacts import tracker_kernels

    return tracker_kernels


class CompiledSensorPath:
    """The tracker state of the compiled path; :meth:`sensor_sample`, :meth:`flush` and
    :meth:`advance` are the Python path's steps (``ContactTracker.update``)."""

    def __init__(self, config: "ContactTrackerConfig", robot_mass_kg: float, g: float) -> None:
        self.config = config
        self.robot_mass_kg = robot_mass_kg
        self.g = g
        k = _tracker_kernels()
        self._k = k
        P = np.zeros(6)
        P[k.P_TOL] = _WINDOW_TOL_S
        P[k.P_MAX_DELAY] = config.max_sensor_delay_samples
        P[k.P_BOUNCE] = config.sensor_bounce_s
        P[k.P_MU] = config.grf.damping_mu
        P[k.P_MIN_SPREAD] = config.grf.plane_min_spread_m
        P[k.P_COS_MAX] = _cos_max(config.grf)
        self._P = P
        self.reset()

    def reset(self) -> None:
        """Forget every sample and stance."""
        k = self._k
        #: per foot, the stance state of the latest resolved sample and its standing height (m)
        self.in_stance = np.zeros(4, dtype=bool)
        self.stand_z = np.full(4, math.nan)
        self._I = np.zeros(k.T_STATE_SIZE, dtype=np.int64)
        self._I[k.T_ROWS : k.T_ROWS + 4] = -1
        self._I[k.T_ROOM] = 1
        self._F = np.array([-np.inf])  # the newest instant whose flags were given out
        self._out_legs = np.zeros(4, dtype=np.int64)
        self._out_n = np.zeros(4, dtype=np.int64)
        self._queue = self._new_queue(_QUEUE_SLOTS)
        self._views_of: tuple | None = None
        self._R = np.empty((4, _ROW_SLOTS, k.ROW_SIZE))

    @staticmethod
    def _new_queue(slots: int) -> tuple[np.ndarray, ...]:
        """Ring arrays: (stamp, speed), J, tau, dq, feet, quaternion, raw flags, bounce window."""
        return (
            np.zeros((slots, 2)),
            np.zeros((slots, 4, 3, 3)),
            np.zeros((slots, 4, 3)),
            np.zeros((slots, 12)),
            np.zeros((slots, 4, 3)),
            np.zeros((slots, 4)),
            np.zeros((slots, 4), dtype=bool),
            np.zeros(slots),
        )

    def _grow(self) -> None:
        """Double the ring (its samples moved to slots 0..n-1 in order) and the rows until the next
        sample fits: a free slot, and room in every foot's rows for each sample it may resolve."""
        k, I = self._k, self._I
        while True:
            head, split, tail = int(I[k.T_HEAD]), int(I[k.T_SPLIT]), int(I[k.T_TAIL])
            queued, rows = tail - head, int(I[k.T_ROWS : k.T_ROWS + 4].max())
            cap, row_cap = self._queue[0].shape[0], self._R.shape[1]
            if queued + 1 < cap and rows + queued + 1 < row_cap:  # the kernels' test (``_set_room``)
                break
            if queued + 1 >= cap:
                order = np.arange(head, tail) % cap
                old, self._queue = self._queue, self._new_queue(2 * cap)
                for new, arr in zip(self._queue, old):
                    new[:queued] = arr[order]
                I[k.T_HEAD], I[k.T_SPLIT], I[k.T_TAIL] = 0, split - head, queued
            if rows + queued + 1 >= row_cap:
                R = np.empty((4, 2 * row_cap, k.ROW_SIZE))
                R[:, :row_cap] = self._R
                self._R = R
        I[k.T_ROOM] = 1

    def __getstate__(self) -> dict:
        """Copies and pickles hold the arrays; the kernels' module and the read-only views (views of
        these very arrays) are made again on the other side."""
        state = self.__dict__.copy()
        for key in ("_k", "_views"):
            state.pop(key, None)
        state["_views_of"] = None
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._k = _tracker_kernels()

    def _core_args(self) -> tuple:
        """The state every kernel entry takes first: ``I``, ``P``, the rows, the stance state, the closed feet."""
        return (self._I, self._P, self._R, self.in_stance, self.stand_z, self._out_legs, self._out_n)

    def _state_args(self) -> tuple:
        queue = self._queue
        if self._views_of is not queue:  # read-only views of J, tau, dq, feet, quaternion (the estimate's inputs)
            self._views = tuple(a.view() for a in queue[1:6])
            for v in self._views:
                v.setflags(write=False)
            self._views_of = queue
        return (*self._core_args(), *queue, *self._views)

    def _collect(self, closed: int) -> list[ContactOutcome]:
        """The outcomes of the stances a kernel call closed, and of those the resolution closes after it."""
        outcomes: list[ContactOutcome] = []
        k, I = self._k, self._I
        while True:
            for i in range(closed):
                leg, n = int(self._out_legs[i]), int(self._out_n[i])
                record = _record_from_rows(leg, self._R[leg, :n], False)
                outcomes.append(outcome_from_stance(record, self.config, self.robot_mass_kg, self.g))
            if not I[k.T_MORE]:
                return outcomes
            closed = k.tracker_resolve(*self._state_args(), False)

    def sensor_sample(self, sample: ProprioSample) -> list[ContactOutcome]:
        """A sample with contact flags: queued, and the samples whose flags are known resolved."""
        if not self._I[self._k.T_ROOM]:
            self._grow()
        closed = self._k.tracker_sensor(
            *self._state_args(),
            self._F,
            sample.stamp_s,
            sample.base_speed_xy(),
            sample.foot_jacobians_base,
            sample.tau,
            sample.dq,
            sample.foot_pos_odom,
            sample.base_quat_odom,
            sample.contact_stamp_s,
            sample.contact_flags,
            sample.foot_force is not None,
        )
        return self._collect(closed)

    def flush(self) -> list[ContactOutcome]:
        """The sensor stopped reporting: the waiting samples keep the last flags and are resolved."""
        k, I = self._k, self._I
        if not I[k.T_ROOM]:
            self._grow()
        if I[k.T_TAIL] == I[k.T_HEAD]:  # nothing waits (the torque rule's every sample): no kernel call
            return []
        return self._collect(k.tracker_resolve(*self._state_args(), True))

    def advance(self, sample: ProprioSample, state: np.ndarray, est: "GrfEstimate") -> list[ContactOutcome]:
        """Give ``sample`` its torque-rule ``state`` with the estimate ``est`` (after :meth:`flush`)."""
        closed = self._k.tracker_advance(
            *self._core_args(),
            self._queue[0],
            sample.stamp_s,
            sample.base_speed_xy(),
            sample.tau.reshape(4, 3),
            sample.dq,
            sample.foot_pos_odom,
            np.asarray(state, dtype=bool),
            est.normal_n,
            est.tangential_norm_n.copy(),  # writable, as the kernels' own estimates are
            est.kappa,
        )
        return self._collect(closed)


@functools.cache
def load_compiled_tracker() -> float:
    """Compile or load (numba's cache) the tracker kernels now, for the argument types the tracker
    passes (a sample's read-only arrays, an estimate's arrays), so that no sample pays for it; the
    wall time in ms of the first call in this process (later calls return it at once)."""
    from traversability.contacts.config import ContactTrackerConfig

    t0 = time.perf_counter()
    config = ContactTrackerConfig(grf=GrfConfig(backend="compiled"))
    path = CompiledSensorPath(config, 15.0, 9.81)
    sample = None
    for i, loaded in enumerate((False, True, True, False, False)):  # one stance opens and closes
        sample = warmup_sample(0.004 * i, np.full(4, loaded), np.full(4, 50.0 if loaded else 0.0))
        path.sensor_sample(sample)
    path.flush()
    est = estimate_grf(sample, path.in_stance, config.grf)
    path.advance(sample, path.in_stance.copy(), est)
    return 1e3 * (time.perf_counter() - t0)
