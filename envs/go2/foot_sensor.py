"""A simulated Go2 foot-force sensor: per foot, the normal contact force, as the robot reports it.

The real Go2 reports one foot force per leg in its low-level state (a pressure sensor in
each foot). This module simulates that reading from PyBullet so that the contact tracker
can detect touchdown at the first contact instead of when the leg torques show a load.

Sensor model, per foot ``i`` and control tick ``k`` (all forces in N):

    f_true(k)  = sum of PyBullet's contact normal forces (getContactPoints [9]) on the
                 foot link, against any other body, at the instant of the tick's state
    f_raw(k)   = f_true(k) + bias_n + noise_std_n * e(k),  e ~ N(0, 1) (seeded Generator)
    f_meas(k)  = clip(quantum_n * round(f_raw(k) / quantum_n), 0, saturation_n)
                 (a load cell reads compression only; quantum_n = 0: no quantisation)
    contact(k) = hysteresis on f_meas: set when f_meas > touchdown_force_n, cleared when
                 f_meas < liftoff_force_n
    reported at tick k + latency_ticks, stamped with its measurement time

The sensor reads only contact normal forces: it never sees surface labels or friction.
Default thresholds follow one rule, written down before any walk was measured: touchdown
at ``|bias| + 5 sigma`` (a false touchdown from noise alone has probability ~3e-7 per foot
and tick), liftoff at ``|bias| + 2.5 sigma`` (a hysteresis band of 2.5 sigma). With the
defaults (sigma 2 N, bias 0) that is 10 N and 5 N; a trotting Go2 carries 60-80 N per
stance foot. Saturation 400 N (~2.7 body weights) and a 1 N quantum are our choices for a
plausible low-cost load cell; one control tick of latency (4 ms) stands for the bus.

Call :meth:`FootForceSensor.sample` once per control tick, at the instant the tick's state
is read (before the physics steps of the tick); it returns the reading due at that tick.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Optional

import numpy as np
import pybullet as p


def _check_number(name: str, value: float, low: float, allow_equal: bool = True) -> None:
    ok = (
        isinstance(value, (int, float, np.integer, np.floating))
        and not isinstance(value, bool)
        and np.isfinite(value)
        and (value >= low if allow_equal else value > low)
    )
    if not ok:
        bound = f">= {low:g}" if allow_equal else f"> {low:g}"
        raise ValueError(f"FootForceSensorConfig.{name} must be a finite number {bound}, got {value!r}")


@dataclass(frozen=True)
class FootForceSensorConfig:
    """Foot-force sensor model (module docstring); ``enabled=False`` means no sensor.

    noise_std_n: white noise sigma, N; bias_n: constant offset, N; saturation_n: largest
    reading, N; latency_ticks: control ticks between measurement and report; quantum_n:
    resolution, N (0 = none); touchdown_force_n / liftoff_force_n: the hysteresis of the
    contact flags, N; seed: seed of the noise Generator.
    """

    enabled: bool = True
    noise_std_n: float = 2.0
    bias_n: float = 0.0
    saturation_n: float = 400.0
    latency_ticks: int = 1
    quantum_n: float = 1.0
    touchdown_force_n: float = 10.0
    liftoff_force_n: float = 5.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ValueError(f"FootForceSensorConfig.enabled must be true or false, got {self.enabled!r}")
        _check_number("noise_std_n", self.noise_std_n, 0.0)
        _check_number("bias_n", self.bias_n, -np.inf, allow_equal=False)
        _check_number("saturation_n", self.saturation_n, 0.0, allow_equal=False)
        _check_number("quantum_n", self.quantum_n, 0.0)
        _check_number("liftoff_force_n", self.liftoff_force_n, 0.0)
        for name in ("latency_ticks", "seed"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
                raise ValueError(f"FootForceSensorConfig.{name} must be an integer >= 0, got {v!r}")
        if not (self.liftoff_force_n < self.touchdown_force_n < self.saturation_n):
            raise ValueError(
                "FootForceSensorConfig.touchdown_force_n must lie between liftoff_force_n "
                f"({self.liftoff_force_n!r}) and saturation_n ({self.saturation_n!r}), "
                f"got {self.touchdown_force_n!r}"
            )
        if self.quantum_n >= self.touchdown_force_n - self.liftoff_force_n and self.quantum_n > 0:
            raise ValueError(
                f"FootForceSensorConfig.quantum_n must be finer than the hysteresis band "
                f"({self.touchdown_force_n - self.liftoff_force_n:g} N), got {self.quantum_n!r}"
            )


@dataclass(frozen=True)
class FootForceReading:
    """One report: ``stamp_s`` is the measurement time (s), ``force_n`` (4,) N, ``contact`` (4,) bool."""

    stamp_s: float
    force_n: np.ndarray
    contact: np.ndarray


def _measure_floats(true_n: list[float], noise: list[float] | None, cfg: FootForceSensorConfig) -> list[float]:
    """The sensor model of :meth:`FootForceSensor.measure` on plain floats, numpy's operations in
    numpy's order: ``(f + bias) + sigma e``, ``q * rint(f / q)`` (``round`` on a float is
    round-half-even, as ``rint``), and ``np.clip``'s ``min(max(f, 0), saturation)`` with
    numpy's comparisons (``a > b ? a : b``: a -0.0 reading clips to 0.0, as there)."""
    out = []
    bias, sigma, quantum, sat = cfg.bias_n, cfg.noise_std_n, cfg.quantum_n, cfg.saturation_n
    for i, t in enumerate(true_n):
        f = t + bias
        if noise is not None:
            f = f + sigma * noise[i]
        if quantum > 0:
            r = f / quantum
            f = quantum * (float(round(r)) if math.isfinite(r) else r)
        if f != f:  # NaN stays NaN, as in np.clip
            out.append(f)
            continue
        f = f if f > 0.0 else 0.0
        out.append(f if f < sat else sat)
    return out


class FootForceSensor:
    """Four foot-force sensors on a robot in a PyBullet client (module docstring).

    ``body_id`` and ``foot_link_ids`` (FL, FR, RL, RR) name the feet; ``clock`` returns the
    simulation time (s) of the current physics state; ``contact_points`` (optional) returns
    ``getContactPoints(bodyA=body_id)`` of that state (a robot's shared per-step query).
    """

    def __init__(
        self,
        client_id: int,
        body_id: int,
        foot_link_ids: list[int],
        clock,
        config: FootForceSensorConfig = FootForceSensorConfig(),
        contact_points=None,
    ) -> None:
        if not isinstance(config, FootForceSensorConfig):
            raise TypeError(f"FootForceSensor needs a FootForceSensorConfig, got {type(config).__name__}")
        if not config.enabled:
            raise ValueError("FootForceSensor: the config is disabled (enabled=false); build no sensor")
        if len(foot_link_ids) != 4:
            raise ValueError(f"FootForceSensor needs 4 foot links, got {len(foot_link_ids)}")
        self.client_id = client_id
        self.body_id = body_id
        self._leg_of_link = {int(link): leg for leg, link in enumerate(foot_link_ids)}
        self.clock = clock
        self._contact_points = contact_points or (
            lambda: p.getContactPoints(bodyA=self.body_id, physicsClientId=self.client_id)
        )
        self.config = config
        self.rng = np.random.default_rng(config.seed)
        self.reset()

    @classmethod
    def for_robot(cls, robot, config: FootForceSensorConfig = FootForceSensorConfig()) -> "FootForceSensor":
        """The sensor of a :class:`envs.go2.robot.Go2Robot`."""
        return cls(
            robot.client_id,
            robot.body_id,
            list(robot.foot_link_ids),
            lambda: robot.time_s,
            config,
            robot.contact_points,
        )

    def reset(self) -> None:
        """Forget the reports in flight and the contact state (the noise stream goes on)."""
        self._queue: deque[FootForceReading] = deque()
        self._contact = np.zeros(4, dtype=bool)

    def true_normal_force_n(self) -> np.ndarray:
        """(4,) the simulator's contact normal force on each foot now, N (the sensor's input)."""
        f = [0.0] * 4
        for c in self._contact_points():
            leg = self._leg_of_link.get(c[3])
            if leg is not None and c[2] != self.body_id:
                f[leg] += c[9]
        return np.array(f)

    def measure(self, true_force_n: np.ndarray) -> np.ndarray:
        """The sensor model on a (4,) true normal force: bias, noise, quantisation, saturation."""
        cfg = self.config
        f = np.asarray(true_force_n, dtype=float)
        if f.shape != (4,):
            raise ValueError(f"true_force_n must have shape (4,), got {f.shape}")
        noise = self.rng.standard_normal(4).tolist() if cfg.noise_std_n > 0 else None
        return np.array(_measure_floats(f.tolist(), noise, cfg))

    def sample(self) -> FootForceReading:
        """Measure now and return the report due now: the measurement ``latency_ticks`` ago.

        Right after :meth:`reset` fewer measurements exist; the oldest one is reported
        again (its stamp says so) until the latency is filled.
        """
        cfg = self.config
        force = self.measure(self.true_normal_force_n())
        f = force.tolist()
        was = self._contact.tolist()
        lo, td = cfg.liftoff_force_n, cfg.touchdown_force_n
        self._contact = np.array([f[i] >= lo if was[i] else f[i] > td for i in range(4)])  # the hysteresis
        force.setflags(write=False)
        contact = self._contact  # a new array each sample, never written in place: the report shares it
        contact.setflags(write=False)
        self._queue.append(FootForceReading(float(self.clock()), force, contact))
        while len(self._queue) > cfg.latency_ticks + 1:
            self._queue.popleft()
        return self._queue[0]


def make_foot_sensor(robot, config: Optional[FootForceSensorConfig]) -> Optional[FootForceSensor]:
    """A sensor for ``robot``, or None when ``config`` is None or disabled (no sensor)."""
    if config is None or not config.enabled:
        return None
    return FootForceSensor.for_robot(robot, config)
