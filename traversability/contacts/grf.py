"""Ground-reaction forces from joint torques, and their normal/tangential split.

Paper, Sec. III-B, Eq. (paper_damped_grf): at each stance sample the GRF is estimated with
a damped inverse of the leg Jacobian, ``J (J^T J + mu^2 I)^-1 tau`` with ``mu = 1e-3``; the
force is rotated into odom and resolved along the upward normal of the local support plane
(fitted to >= 3 stance feet, horizontal otherwise or when degenerate) into the normal
component ``F_n`` and the tangential component ``F_t``.

Sign convention (ours; the paper leaves it implicit). In a quasi-static stance the motor
torque that holds the leg balances the ground reaction, ``tau ~= -J^T F_ground``, where
``F_ground`` (N) is the force the ground applies *to the foot*, in the base frame, and ``J``
is d(foot position in base)/d(leg joints). Hence

    F_ground_base = -J (J^T J + mu^2 I)^-1 tau            (Eq. paper_damped_grf, negated)

so that ``F_n > 0`` when the ground pushes the foot up. Leg inertia and gravity are not
compensated (as in the paper), so a swinging leg shows a few newtons.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np

from common.checks import check_positive  # noqa: F401  (re-exported for contacts.py)
from common.config import ConfigMixin
from common.fastnp import all_finite, singular_values, solve, svd_full
from traversability.contacts.proprio import ProprioSample, quat_xyzw_to_matrix, warmup_sample  # noqa: F401  (re-exported)

#: values of ``GrfConfig.backend``
GRF_BACKENDS: tuple[str, ...] = ("reference", "compiled")


@dataclass(frozen=True)
class GrfConfig(ConfigMixin):
    """GRF estimation settings.

    * ``damping_mu``: the damping ``mu`` of Eq. (paper_damped_grf) (m/rad, same units as J).
    * ``plane_min_spread_m``: RMS spread of the stance feet across their main direction below
      which the feet count as collinear and the plane as degenerate (m).
    * ``plane_max_tilt_rad``: a fitted plane tilted more than this from horizontal is taken as
      degenerate (rad).
    * ``backend``: ``"reference"`` (default: numpy and LAPACK, the numbers of every report) or
      ``"compiled"`` (the numba kernels of :mod:`traversability.contacts.grf_kernels`: the same
      estimate to rounding, several times faster per sample; not bit for bit).
    """

    damping_mu: float = 1e-3
    plane_min_spread_m: float = 0.02
    plane_max_tilt_rad: float = float(np.deg2rad(40.0))
    backend: str = "reference"

    def __post_init__(self) -> None:
        if self.backend not in GRF_BACKENDS:
            raise ValueError(f"GrfConfig.backend must be one of {list(GRF_BACKENDS)}, got {self.backend!r}")
        check_positive("GrfConfig", "damping_mu", self.damping_mu, allow_zero=True)
        check_positive("GrfConfig", "plane_min_spread_m", self.plane_min_spread_m, allow_zero=True)
        if not (0.0 < self.plane_max_tilt_rad <= np.pi / 2):
            raise ValueError(f"GrfConfig.plane_max_tilt_rad must be in (0, pi/2], got {self.plane_max_tilt_rad!r}")


@dataclass(frozen=True, eq=False)
class GrfEstimate:
    """Per-leg GRF of one sample (legs FL, FR, RL, RR). Forces in N, the ground on the foot.

    ``valid[leg]`` is False where torques or the Jacobian were missing (those rows are NaN).
    ``plane_fitted`` tells whether ``plane_normal_odom`` came from >= 3 stance feet (True)
    or is the horizontal fallback (False).
    """

    force_base: np.ndarray  # (4, 3)
    force_odom: np.ndarray  # (4, 3)
    normal_n: np.ndarray  # (4,)   F_n = F . n
    tangential_odom: np.ndarray  # (4, 3) F_t = F - F_n n
    kappa: np.ndarray  # (4,)   sigma_min(J) / sigma_max(J)
    plane_normal_odom: np.ndarray  # (3,)  unit, z > 0
    plane_fitted: bool

    @property
    def valid(self) -> np.ndarray:
        """(4,) bool: the leg's force is finite (computed when read; the tracker never reads it)."""
        return np.all(np.isfinite(self.force_odom), axis=1)

    @property
    def tangential_norm_n(self) -> np.ndarray:
        """``||F_t||`` per leg (N); the compiled backend's kernel computes it with the split (its
        estimates then hold ``tangential_odom`` and the norm read-only, so they cannot disagree)."""
        norm = self.__dict__.get("_tangential_norm_n")
        if norm is not None:
            return norm
        t = self.tangential_odom
        return np.sqrt(np.add.reduce(t * t, axis=-1))  # np.linalg.norm(t, axis=-1)'s own arithmetic


def damped_grf_base(jacobians: np.ndarray, tau: np.ndarray, damping_mu: float = 1e-3) -> np.ndarray:
    """Ground-on-foot force in the base frame, ``-J (J^T J + mu^2 I)^-1 tau`` (N).

    Eq. (paper_damped_grf) with our sign convention (module docstring). ``jacobians`` is
    (..., 3, 3) in m/rad, ``tau`` (..., 3) in N m; rows with a non-finite input give NaN.
    """
    J = np.asarray(jacobians, dtype=np.float64)
    t = np.asarray(tau, dtype=np.float64)
    if J.shape[-2:] != (3, 3) or t.shape[-1:] != (3,) or J.shape[:-2] != t.shape[:-1]:
        raise ValueError(f"damped_grf_base: need J (..., 3, 3) and tau (..., 3), got {J.shape} and {t.shape}")
    check_positive("damped_grf_base", "damping_mu", damping_mu, allow_zero=True)
    return _damped_grf(J, t, damping_mu, all_finite(J) and all_finite(t))


def _damped_grf(J: np.ndarray, t: np.ndarray, damping_mu: float, finite: bool) -> np.ndarray:
    """:func:`damped_grf_base` of checked float64 arrays; ``finite``: every entry of J and t is."""
    if finite:  # every row usable: the same products without the masking copies
        return -(J @ _damped_solve(J, t, damping_mu))[..., 0]
    ok = np.all(np.isfinite(J), axis=(-2, -1)) & np.all(np.isfinite(t), axis=-1)
    Js = np.where(ok[..., None, None], J, _EYE3)
    ts = np.where(ok[..., None], t, 0.0)
    force = -(Js @ _damped_solve(Js, ts, damping_mu))[..., 0]
    return np.where(ok[..., None], force, np.nan)


_EYE3 = np.eye(3)
_DAMPING: dict[float, np.ndarray] = {}


def _damped_solve(J: np.ndarray, t: np.ndarray, damping_mu: float) -> np.ndarray:
    """``(J^T J + mu^2 I)^-1 tau`` as (..., 3, 1); the pseudo-inverse where that matrix is singular."""
    damping = _DAMPING.get(damping_mu)
    if damping is None:
        damping = _DAMPING[damping_mu] = (damping_mu**2) * _EYE3
    A = J.swapaxes(-1, -2) @ J + damping  # the view np.swapaxes returns
    try:
        return solve(A, t[..., None])
    except np.linalg.LinAlgError:  # singular J with mu = 0: fall back to the pseudo-inverse
        return np.linalg.pinv(A) @ t[..., None]


def jacobian_conditioning(jacobians: np.ndarray) -> np.ndarray:
    """``kappa = sigma_min(J) / sigma_max(J)`` in [0, 1] per Jacobian (..., 3, 3); NaN if missing."""
    J = np.asarray(jacobians, dtype=np.float64)
    return _conditioning(J, all_finite(J))


def _conditioning(J: np.ndarray, finite: bool) -> np.ndarray:
    """:func:`jacobian_conditioning` of a float64 stack; ``finite``: every entry of J is."""
    if finite:
        s = singular_values(J)
        if s.ndim == 2:  # a stack of Jacobians (the sample's four): per row on floats
            # IEEE division, as np.divide's; 0 where sigma_max is 0
            return np.array([r[-1] / r[0] if r[0] > 0 else 0.0 for r in s.tolist()])
        return _kappa(s)
    ok = np.all(np.isfinite(J), axis=(-2, -1))
    return np.where(ok, _kappa(singular_values(np.where(ok[..., None, None], J, 0.0))), np.nan)


def _kappa(s: np.ndarray) -> np.ndarray:
    smax = s[..., 0]
    return np.divide(s[..., -1], smax, out=np.zeros_like(smax), where=smax > 0)


def support_plane_normal(
    foot_pos_odom: np.ndarray, stance: Optional[np.ndarray], config: GrfConfig = GrfConfig()
) -> tuple[np.ndarray, bool]:
    """Upward unit normal of the support plane and whether it was fitted (Sec. III-B).

    Least-squares plane through the odom positions of the stance feet (``stance`` (4,) bool;
    None = unknown). Fewer than 3 stance feet with finite positions, collinear feet (RMS
    spread across the main direction below ``plane_min_spread_m``) or a plane tilted more
    than ``plane_max_tilt_rad`` give the horizontal plane ``(0, 0, 1)`` and ``False``.
    """
    pos = np.asarray(foot_pos_odom, dtype=np.float64)
    if pos.shape != (4, 3):
        raise ValueError(f"support_plane_normal: foot_pos_odom must be (4, 3), got {pos.shape}")
    return _plane(pos, stance, config, all_finite(pos))


_COS: dict[float, float] = {}


def _plane(pos: np.ndarray, stance: Optional[np.ndarray], config: GrfConfig, finite: bool) -> tuple[np.ndarray, bool]:
    """:func:`support_plane_normal` of a checked (4, 3) float64 ``pos``; ``finite``: every foot position is."""
    if stance is None:
        return np.array([0.0, 0.0, 1.0]), False
    mask = np.asarray(stance, dtype=bool)
    if mask.shape != (4,):
        raise ValueError(f"support_plane_normal: stance must be (4,) bool, got {mask.shape}")
    pts = pos[mask] if finite else pos[mask & np.all(np.isfinite(pos), axis=1)]
    n = len(pts)
    if n < 3:
        return np.array([0.0, 0.0, 1.0]), False
    # pts.mean(axis=0) is this sum divided by the count (numpy's _mean)
    centred = pts - np.add.reduce(pts, 0) / n
    _, s, vt = svd_full(centred)
    if s[1] / math.sqrt(n) < max(config.plane_min_spread_m, 1e-12):  # math.sqrt = np.sqrt (IEEE)
        return np.array([0.0, 0.0, 1.0]), False
    normal = vt[2] / math.sqrt(vt[2].dot(vt[2]))  # np.linalg.norm's arithmetic for a vector
    if normal[2] < 0:
        normal = -normal
    if normal[2] < _cos_max(config):
        return np.array([0.0, 0.0, 1.0]), False
    return normal, True


def estimate_grf(
    sample: ProprioSample,
    stance: Optional[np.ndarray] = None,
    config: GrfConfig = GrfConfig(),
    force_base: Optional[np.ndarray] = None,
) -> GrfEstimate:
    """Per-leg GRF of ``sample`` in odom, split along the support-plane normal.

    ``stance`` (4,) bool chooses the feet that define the support plane; by default the
    sample's ``contact_flags`` (horizontal plane when neither is available). Eq.
    (paper_damped_grf), then ``F_n = F . n`` and ``F_t = F - F_n n`` (N). ``force_base``
    (4, 3), N, replaces the torque-based force (e.g. the realised-force option,
    :mod:`traversability.grf_realised`); the split is the same.
    """
    if not isinstance(sample, ProprioSample):
        raise TypeError(f"estimate_grf needs a ProprioSample, got {type(sample).__name__}")
    if stance is None:
        stance = sample.contact_flags
    if config.backend == "compiled":
        return _estimate_compiled(sample, stance, config, force_base)
    # the sample's arrays are float64 of the right shapes and config's damping is checked:
    # the public functions' checks are skipped, and finiteness is asked of the sample (cached)
    J = sample.foot_jacobians_base
    j_finite = sample.finite("foot_jacobians_base")
    if force_base is None:
        force_base = _damped_grf(J, sample.tau.reshape(4, 3), config.damping_mu, j_finite and sample.finite("tau"))
    kappa = _conditioning(J, j_finite)
    normal, fitted = _plane(sample.foot_pos_odom, stance, config, sample.finite("foot_pos_odom"))
    return _split(sample, force_base, kappa, normal, fitted)


def estimate_grf_like(
    sample: ProprioSample, like: GrfEstimate, force_base: np.ndarray, config: Optional[GrfConfig] = None
) -> GrfEstimate:
    """:func:`estimate_grf` of the same ``sample`` for another base-frame force ``force_base``.

    ``like`` is the sample's estimate with the same ``stance`` and config: its support plane
    and Jacobian conditioning (which do not depend on the force) are reused, not refitted;
    the result equals ``estimate_grf(sample, stance, config, force_base)``. ``config`` (the
    one ``like`` was made with) picks the backend of the split; None: the reference.
    """
    if config is not None and config.backend == "compiled":
        return _split_compiled(sample, force_base, like.kappa, like.plane_normal_odom, like.plane_fitted)
    return _split(sample, force_base, like.kappa, like.plane_normal_odom, like.plane_fitted)


def _checked_force(force_base: np.ndarray) -> np.ndarray:
    """``force_base`` as a float64 (4, 3) array (one leg per row, N)."""
    force_base = np.asarray(force_base, dtype=np.float64)
    if force_base.shape != (4, 3):
        raise ValueError(f"estimate_grf: force_base must be (4, 3), got {force_base.shape}")
    return force_base


def _new_estimate(force_base, force_odom, fn, ft, kappa, normal, fitted, ft_norm=None) -> GrfEstimate:
    """A :class:`GrfEstimate` of these fields, stored as its (frozen) __init__ would, without one
    object.__setattr__ each; ``ft_norm``: ``||F_t||`` as the kernels computed it, kept for
    :attr:`GrfEstimate.tangential_norm_n`."""
    est = object.__new__(GrfEstimate)
    est.__dict__.update(
        force_base=force_base,
        force_odom=force_odom,
        normal_n=fn,
        tangential_odom=ft,
        kappa=kappa,
        plane_normal_odom=normal,
        plane_fitted=fitted,
    )
    if ft_norm is not None:
        # the cached norm stands for these forces: neither may change in place afterwards
        ft.setflags(write=False)
        ft_norm.setflags(write=False)
        est.__dict__["_tangential_norm_n"] = ft_norm
    return est


_KERNELS = None  # traversability.contacts.grf_kernels, imported (numba) at the first compiled estimate
_NO_FORCE = np.zeros((4, 3))  # the unused force argument when the force comes from the torques


def _kernels():
    global _KERNELS
    if _KERNELS is None:
        from traversability.contacts import grf_kernels

        _KERNELS = grf_kernels
    return _KERNELS


def _cos_max(config: GrfConfig) -> float:
    cos_max = _COS.get(config.plane_max_tilt_rad)
    if cos_max is None:
        cos_max = _COS[config.plane_max_tilt_rad] = float(np.cos(config.plane_max_tilt_rad))
    return cos_max


_NO_STANCE = np.zeros(4, dtype=bool)


def _estimate_compiled(
    sample: ProprioSample, stance: Optional[np.ndarray], config: GrfConfig, force_base: Optional[np.ndarray]
) -> GrfEstimate:
    """:func:`estimate_grf` by the kernels of :mod:`traversability.contacts.grf_kernels` (``backend: compiled``)."""
    use_tau = force_base is None
    force_in = _NO_FORCE if use_tau else _checked_force(force_base)
    if stance is None:
        has_stance, mask = False, _NO_STANCE
    else:
        # a writable copy: sensor flags are read-only, the tracker's states are not, and numba
        # compiles a kernel once per array type
        mask = np.array(stance, dtype=bool)
        if mask.shape != (4,):
            raise ValueError(f"support_plane_normal: stance must be (4,) bool, got {mask.shape}")
        has_stance = True
    out = _kernels().estimate(
        sample.foot_jacobians_base,
        sample.tau.reshape(4, 3),
        force_in,
        use_tau,
        sample.foot_pos_odom,
        mask,
        has_stance,
        sample.base_quat_odom,  # the kernel builds the rotation (and checks the quaternion)
        config.damping_mu,
        config.plane_min_spread_m,
        _cos_max(config),
    )
    return _new_estimate(*out)


def _split_compiled(
    sample: ProprioSample, force_base: np.ndarray, kappa: np.ndarray, normal: np.ndarray, fitted: bool
) -> GrfEstimate:
    """:func:`_split` by the compiled kernel."""
    force_base = _checked_force(force_base)
    fo, fn, ft, ftn = _kernels().split(force_base, sample.base_quat_odom, normal)
    return _new_estimate(force_base, fo, fn, ft, kappa, normal, fitted, ftn)


def damped_grf_compiled(J: np.ndarray, tau: np.ndarray, damping_mu: float) -> np.ndarray:
    """:func:`damped_grf_base` of checked float64 (4, 3, 3) and (4, 3) arrays by the compiled kernel."""
    return _kernels().damped_grf(J, tau, damping_mu)


@functools.cache
def load_compiled_grf() -> float:
    """Compile or load (numba's cache) the kernels of ``backend: compiled`` now, for the argument
    types the tracker and the realised-force option pass, so that no sample pays for it; the wall
    time in ms of the first call in this process (later calls return it at once)."""
    t0 = time.perf_counter()
    sample = warmup_sample(0.0, np.ones(4, dtype=bool))
    compiled = GrfConfig(backend="compiled")
    est = estimate_grf(sample, None, compiled)
    estimate_grf(sample, np.ones(4, dtype=bool), compiled, force_base=np.ones((4, 3)))
    estimate_grf_like(sample, est, np.ones((4, 3)), compiled)
    damped_grf_compiled(sample.foot_jacobians_base, np.ones((4, 3)), compiled.damping_mu)
    # the realised-force option's kernel, with a sample's read-only arrays
    fields = ("base_quat_odom", "base_pos_odom", "q", "dq", "base_lin_vel_odom", "base_ang_vel_odom")
    _kernels().realised_state(*(getattr(sample, k) for k in fields), 0.0, np.zeros(18), 0.0, False)
    return 1e3 * (time.perf_counter() - t0)


def _split(
    sample: ProprioSample, force_base: np.ndarray, kappa: np.ndarray, normal: np.ndarray, fitted: bool
) -> GrfEstimate:
    """Rotate ``force_base`` into odom and split it along ``normal``: F_n = F . n, F_t = F - F_n n."""
    force_base = _checked_force(force_base)
    if sample.finite("base_quat_odom"):
        force_odom = force_base @ sample.base_rot_odom().T
    else:
        force_odom = np.full((4, 3), np.nan)
    fn = force_odom @ normal
    ft = force_odom - fn[:, None] * normal[None, :]
    return _new_estimate(force_base, force_odom, fn, ft, kappa, normal, fitted)
