"""One synchronized proprioceptive sample: what the robot side hands to the contact tracker.

Paper, Sec. III-B: the contact indicators (Eqs. paper_planar_foot_slip to
paper_touchdown_loading_rate) are computed from "joint torque measurements and the analytic
leg Jacobian" at each synchronized stance sample ``t_r``, with foot positions and base
motion expressed in the ROS 2 ``odom`` frame.

The robot side fills a :class:`ProprioSample` every control tick: in simulation ``envs/``
computes the foot Jacobians with its pinocchio model; on a real robot its own stack does.
This module is plain numpy (no pybullet, no envs), so recorded logs can be replayed.

Conventions
-----------
* Leg order ``FL, FR, RL, RR``; joint order per leg ``hip, thigh, calf``; the 12-vectors
  ``q``, ``dq``, ``tau`` are ``[FL_hip, FL_thigh, FL_calf, FR_hip, ...]``.
* ``tau`` is the *measured* joint torque (N m), ``q`` in rad, ``dq`` in rad/s.
* ``base_quat_odom`` is ``(x, y, z, w)`` and rotates base-frame vectors into odom.
* ``foot_jacobians_base[leg]`` is d(foot position in the base frame) / d(that leg's 3 joint
  angles), in m/rad.
* NaN entries mean "not measured"; the tracker then gives the affected indicators zero
  confidence. Shapes are always checked.
* ``foot_force`` (optional, (4,), N) is the foot-force sensor's normal force per foot (the
  Go2 reports one per leg) and ``contact_flags`` (optional, (4,) bool) its contact state.
  A sensor reports late: ``foot_force_stamp_s`` (<= ``stamp_s``) is the instant that
  ``foot_force`` and ``contact_flags`` describe; omitted, they describe ``stamp_s``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, Optional

import numpy as np

from common.fastnp import all_finite

#: leg names, in the order used by every per-leg array
FOOT_NAMES: tuple[str, ...] = ("FL", "FR", "RL", "RR")
#: joint names within one leg
LEG_JOINT_NAMES: tuple[str, ...] = ("hip", "thigh", "calf")
#: the 12 joint names in array order
JOINT_NAMES: tuple[str, ...] = tuple(f"{leg}_{j}" for leg in FOOT_NAMES for j in LEG_JOINT_NAMES)

_ARRAY_SHAPES: dict[str, tuple[int, ...]] = {
    "q": (12,),
    "dq": (12,),
    "tau": (12,),
    "base_pos_odom": (3,),
    "base_quat_odom": (4,),
    "base_lin_vel_odom": (3,),
    "base_ang_vel_odom": (3,),
    "foot_pos_odom": (4, 3),
    "foot_jacobians_base": (4, 3, 3),
}


_F64 = np.dtype(np.float64)
#: the optional fields and their value when omitted
_OPTIONAL_NONE: dict[str, None] = {"contact_flags": None, "foot_force": None, "foot_force_stamp_s": None}


def _as_float_array(name: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    if type(value) is np.ndarray and value.dtype == _F64 and value.shape == shape:
        arr = value.copy()  # the common case (a robot state's arrays): the same C-ordered copy
        arr.setflags(write=False)
        return arr
    try:
        arr = np.array(value, dtype=np.float64)  # copy: the sample owns its data
    except (TypeError, ValueError) as exc:
        raise TypeError(f"ProprioSample.{name} must be numeric with shape {shape}: {exc}") from None
    if arr.shape != shape:
        raise ValueError(f"ProprioSample.{name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def quat_xyzw_to_matrix(quat_xyzw: np.ndarray) -> np.ndarray:
    """Rotation matrix (3 x 3) of a quaternion ``(x, y, z, w)``; normalised first."""
    q = np.asarray(quat_xyzw, dtype=np.float64)
    if q.shape != (4,):
        raise ValueError(f"quaternion must have shape (4,), got {q.shape}")
    n = math.sqrt(q.dot(q))  # np.linalg.norm's own arithmetic for a vector
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion must be finite and non-zero, got {q.tolist()}")
    x, y, z, w = (q / n).tolist()
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass(frozen=True, eq=False)
class ProprioSample:
    """A synchronized proprioceptive sample at ``stamp_s`` (seconds, monotonic clock).

    Arrays are copied to read-only float64 arrays; ``contact_flags`` (when given) to a
    read-only bool array of shape (4,). See the module docstring for frames and units.
    """

    stamp_s: float
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    base_pos_odom: np.ndarray
    base_quat_odom: np.ndarray
    base_lin_vel_odom: np.ndarray
    base_ang_vel_odom: np.ndarray
    foot_pos_odom: np.ndarray
    foot_jacobians_base: np.ndarray
    contact_flags: Optional[np.ndarray] = None
    foot_force: Optional[np.ndarray] = None
    foot_force_stamp_s: Optional[float] = None

    def __post_init__(self) -> None:
        d = self.__dict__  # frozen: fields are written into the instance dict, not through __setattr__
        try:
            stamp = float(self.stamp_s)
        except (TypeError, ValueError):
            raise TypeError(f"ProprioSample.stamp_s must be a number, got {self.stamp_s!r}") from None
        if not math.isfinite(stamp):
            raise ValueError(f"ProprioSample.stamp_s must be finite, got {stamp}")
        d["stamp_s"] = stamp
        for name, shape in _ARRAY_SHAPES.items():
            d[name] = _as_float_array(name, d[name], shape)
        quat = d["base_quat_odom"]
        # np.linalg.norm's arithmetic; a non-finite quaternion gives inf or NaN here, never < 1e-9
        if math.sqrt(quat.dot(quat)) < 1e-9:
            raise ValueError("ProprioSample.base_quat_odom must be a non-zero quaternion (x, y, z, w)")
        if self.contact_flags is not None:
            flags = np.asarray(self.contact_flags)
            if flags.shape != (4,):
                raise ValueError(f"ProprioSample.contact_flags must have shape (4,), got {flags.shape}")
            if flags.dtype != np.bool_:
                if not np.all(np.isin(flags, (0, 1))):
                    raise ValueError(f"ProprioSample.contact_flags must be booleans (or 0/1), got {flags.tolist()}")
                flags = flags.astype(bool)
            flags = flags.copy()
            flags.setflags(write=False)
            d["contact_flags"] = flags
        if self.foot_force is not None:
            d["foot_force"] = _as_float_array("foot_force", self.foot_force, (4,))
        if self.foot_force_stamp_s is not None:
            try:
                t_f = float(self.foot_force_stamp_s)
            except (TypeError, ValueError):
                raise TypeError(
                    f"ProprioSample.foot_force_stamp_s must be a number, got {self.foot_force_stamp_s!r}"
                ) from None
            if not (math.isfinite(t_f) and t_f <= stamp + 1e-9):
                raise ValueError(f"ProprioSample.foot_force_stamp_s must be finite and <= stamp_s ({stamp}), got {t_f}")
            d["foot_force_stamp_s"] = t_f

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in declaration order (the keys :meth:`from_mapping` accepts)."""
        names = cls.__dict__.get("_field_names")
        if names is None:
            names = tuple(f.name for f in fields(cls))
            setattr(cls, "_field_names", names)
        return names

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any]) -> "ProprioSample":
        """Build a sample from a mapping with the field names as keys.

        ``contact_flags``, ``foot_force`` and ``foot_force_stamp_s`` may be omitted or
        ``None``; every other field is required.
        Unknown keys are refused by name.
        """
        # a dict is a Mapping; the ABC's check (~2 us through typing's alias) is for other types
        if type(data) is not dict and not isinstance(data, Mapping):
            raise TypeError(f"ProprioSample.from_mapping needs a mapping, got {type(data).__name__}")
        known = cls.field_names()
        keys = data.keys()
        known_set = cls.__dict__.get("_field_name_set")
        if known_set is None:
            known_set = frozenset(known)
            setattr(cls, "_field_name_set", known_set)
        if not keys <= known_set:
            unknown = sorted(str(k) for k in data if k not in known)
            raise ValueError(f"ProprioSample: unknown key(s) {unknown}; known keys are {list(known)}")
        missing = [k for k in known if k not in _OPTIONAL_NONE and k not in keys]
        if missing:
            raise ValueError(f"ProprioSample: missing key(s) {missing}")
        # the dataclass __init__ only stores the fields (one object.__setattr__ each, as it is
        # frozen); __post_init__ then checks and copies every one of them, as after __init__
        sample = object.__new__(cls)
        sample.__dict__.update(_OPTIONAL_NONE)
        sample.__dict__.update(data)
        sample.__post_init__()
        return sample

    def to_mapping(self) -> dict[str, Any]:
        """The inverse of :meth:`from_mapping` (arrays as numpy arrays)."""
        return {name: getattr(self, name) for name in self.field_names()}

    def finite(self, name: str) -> bool:
        """Whether every entry of the array field ``name`` is finite.

        The GRF split, the realised-force option and the foot velocities all ask, about
        seven fields: one check of all array fields together answers every question about
        them when the sample is complete (the usual case); otherwise each field is checked once."""
        d = self.__dict__
        every = d.get("_all_finite")
        if every is None:
            every = d["_all_finite"] = all_finite(np.concatenate([d[k].reshape(-1) for k in _ARRAY_SHAPES]))
        if every and name in _ARRAY_SHAPES:
            return True
        cache = d.get("_finite")
        if cache is None:
            cache = d["_finite"] = {}
        ok = cache.get(name)
        if ok is None:
            ok = cache[name] = all_finite(d[name])
        return ok

    def base_speed_xy(self) -> float:
        """Planar base speed ``|v_xy|`` (m/s) in odom, with ``np.linalg.norm``'s arithmetic for a vector."""
        v_xy = self.base_lin_vel_odom[:2]
        return math.sqrt(v_xy.dot(v_xy))

    def base_rot_odom(self) -> np.ndarray:
        """:func:`quat_xyzw_to_matrix` of ``base_quat_odom`` (read-only), computed once per sample.

        The GRF split, the realised-force option and the foot velocities all need it; the
        sample's arrays are read-only, so the cached matrix cannot go stale."""
        R = self.__dict__.get("_base_rot_odom")
        if R is None:
            R = quat_xyzw_to_matrix(self.base_quat_odom)
            R.setflags(write=False)
            self.__dict__["_base_rot_odom"] = R
        return R

    def foot_vel_odom(self) -> np.ndarray:
        """Foot velocities in odom (4, 3), m/s, from the base twist and the leg Jacobians.

        ``v_f = v_b + w_b x (p_f - p_b) + R (J dq_leg)`` (rigid-body kinematics, no
        differencing); NaN rows where an input is missing.
        """
        if not self.finite("base_quat_odom"):
            return np.full((4, 3), np.nan)
        R = self.base_rot_odom()
        rel = self.foot_pos_odom - self.base_pos_odom
        v_leg_base = np.einsum("lij,lj->li", self.foot_jacobians_base, self.dq.reshape(4, 3))
        return self.base_lin_vel_odom + np.cross(self.base_ang_vel_odom, rel) + v_leg_base @ R.T

    @property
    def contact_stamp_s(self) -> float:
        """The instant that ``contact_flags`` and ``foot_force`` describe (s)."""
        return self.stamp_s if self.foot_force_stamp_s is None else self.foot_force_stamp_s

    def leg_tau(self, leg: int) -> np.ndarray:
        """The 3 joint torques (N m) of ``leg`` (0..3 = FL, FR, RL, RR)."""
        return self.tau[3 * leg : 3 * leg + 3]


def warmup_sample(
    stamp_s: float, flags: Optional[np.ndarray], foot_force: Optional[np.ndarray] = None
) -> ProprioSample:
    """A standing sample (identity Jacobians, unit torques) whose arrays have the types of every
    sample's, for compiling the kernels before the first real one."""
    return ProprioSample(
        stamp_s=stamp_s,
        q=np.zeros(12),
        dq=np.zeros(12),
        tau=np.ones(12),
        base_pos_odom=np.zeros(3),
        base_quat_odom=np.array([0.0, 0.0, 0.0, 1.0]),
        base_lin_vel_odom=np.zeros(3),
        base_ang_vel_odom=np.zeros(3),
        foot_pos_odom=np.array([[0.2, 0.1, 0.0], [0.2, -0.1, 0.0], [-0.2, 0.1, 0.0], [-0.2, -0.1, 0.0]]),
        foot_jacobians_base=np.tile(np.eye(3), (4, 1, 1)),
        contact_flags=flags,
        foot_force=foot_force,
        foot_force_stamp_s=None if foot_force is None else stamp_s,
    )
