"""Settings of the contact tracker: detection (sensor flags or the torque rule) and indicators.

Defaults follow DESIGN.md; :mod:`traversability.contacts.tracker` describes the detection,
:mod:`traversability.contacts.outcome` the indicators these settings parameterise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from common.config import ConfigMixin
from traversability.contacts.grf import GrfConfig, check_positive

#: values of ``ContactTrackerConfig.contact_source`` and ``.grf_estimator``
CONTACT_SOURCES: tuple[str, ...] = ("sensor", "torque")
GRF_ESTIMATORS: tuple[str, ...] = ("torque", "realised")


@dataclass(frozen=True)
class ContactTrackerConfig(ConfigMixin):
    """Contact detection and indicator settings (defaults: DESIGN.md).

    * ``n_min_samples`` (N_min): stance samples for full slip confidence.
    * ``kappa_min``: Jacobian conditioning ratio for full force confidence.
    * ``v_min_m_per_s``: mean planar base speed below which CoT gets zero confidence.
    * ``eps_f_n`` (eps_F, N): regulariser of the traction index.
    * ``reject_below``: a contact with min confidence below this is rejected.
    * ``loading_window_s``: length of the touchdown window for the loading rate (s).
    * ``touchdown_force_n`` / ``liftoff_force_n``: hysteresis thresholds on F_n (N).
    * ``light_touch_force_n``, ``still_foot_speed_m_per_s``, ``contact_height_band_m``: the
      light-contact gate (module docstring); 0 turns the speed or the height cue off.
    * ``grf``: :class:`GrfConfig` (damping mu, support-plane checks).
    * ``contact_source``: ``"sensor"`` (contact flags of the foot-force sensor, torque rule
      where a sample has none) or ``"torque"`` (the torque rule only); module docstring.
    * ``grf_estimator``: ``"torque"`` (the paper's) or ``"realised"`` (module docstring).
    * ``max_sensor_delay_samples``: most samples held while waiting for late flags.
    * ``sensor_bounce_s``: an unload of the sensor flags at most this long between two
      loaded samples is a bounce, not a liftoff (s; 0 = off).
    """

    n_min_samples: int = 25
    kappa_min: float = 0.1
    v_min_m_per_s: float = 0.05
    eps_f_n: float = 1.0
    reject_below: float = 0.25
    loading_window_s: float = 0.05
    touchdown_force_n: float = 20.0
    liftoff_force_n: float = 10.0
    still_foot_speed_m_per_s: float = 0.1
    light_touch_force_n: float = 2.0
    contact_height_band_m: float = 0.03
    grf: GrfConfig = field(default_factory=GrfConfig)
    contact_source: str = "sensor"
    grf_estimator: str = "torque"
    max_sensor_delay_samples: int = 8
    sensor_bounce_s: float = 0.02

    def __post_init__(self) -> None:
        name = "ContactTrackerConfig"
        for key, allowed in (("contact_source", CONTACT_SOURCES), ("grf_estimator", GRF_ESTIMATORS)):
            if getattr(self, key) not in allowed:
                raise ValueError(f"{name}.{key} must be one of {list(allowed)}, got {getattr(self, key)!r}")
        m = self.max_sensor_delay_samples
        if not isinstance(m, (int, np.integer)) or isinstance(m, bool) or m < 1:
            raise ValueError(f"{name}.max_sensor_delay_samples must be an integer >= 1, got {m!r}")
        if not isinstance(self.n_min_samples, (int, np.integer)) or self.n_min_samples < 1:
            raise ValueError(f"{name}.n_min_samples must be an integer >= 1, got {self.n_min_samples!r}")
        for key in ("kappa_min", "v_min_m_per_s", "eps_f_n", "loading_window_s", "touchdown_force_n"):
            check_positive(name, key, getattr(self, key))
        for key in (
            "liftoff_force_n",
            "sensor_bounce_s",
            "still_foot_speed_m_per_s",
            "light_touch_force_n",
            "contact_height_band_m",
        ):
            check_positive(name, key, getattr(self, key), allow_zero=True)
        if not (0.0 <= self.reject_below <= 1.0):
            raise ValueError(f"{name}.reject_below must be in [0, 1], got {self.reject_below!r}")
        if self.liftoff_force_n >= self.touchdown_force_n:
            raise ValueError(
                f"{name}: liftoff_force_n ({self.liftoff_force_n}) must be below "
                f"touchdown_force_n ({self.touchdown_force_n}) for hysteresis"
            )
        if not isinstance(self.grf, GrfConfig):
            raise TypeError(f"{name}.grf must be a GrfConfig, got {type(self.grf).__name__}")
