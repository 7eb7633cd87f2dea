"""Single-step stance force QP (quadprog): track desired base accelerations.

World frame, forces are those the ground exerts on the stance feet (N). Rows:
sum f_i = m (a* + g), sum r_i x f_i = I_w alpha*, with r_i from the centre of mass to
foot i (m). Minimise ||A f - b||^2_S + eps ||f||^2 subject to a friction pyramid
|f_x|, |f_y| <= mu f_z and f_min <= f_z <= f_max on stance legs; swing legs carry no force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import quadprog


@dataclass(frozen=True)
class StanceQPConfig:
    """friction: the controller's friction estimate mu (-); f_min_n, f_max_n: normal force
    bounds per stance foot, N; weights: S on (Fx, Fy, Fz, Mx, My, Mz); regularisation:
    eps on ||f||^2.

    The roll-moment weight is kept low (5, against 20 on pitch): with two diagonal feet in
    stance, a roll moment can only come from lateral forces on the 0.3 m lever of the
    legs, and a high weight made the QP ask for lateral forces beyond the friction of
    ice (the trot fell at friction 0.2; with 5 it walks at 0.2 and 0.15, see ``walk``)."""

    friction: float = 0.4
    f_min_n: float = 5.0
    f_max_n: float = 180.0
    weights: tuple[float, float, float, float, float, float] = (1.0, 1.0, 2.0, 5.0, 20.0, 10.0)
    regularisation: float = 1e-4

    def __post_init__(self) -> None:
        if self.friction <= 0:
            raise ValueError(f"friction must be > 0, got {self.friction}")
        if not 0 <= self.f_min_n < self.f_max_n:
            raise ValueError(f"need 0 <= f_min_n < f_max_n, got {self.f_min_n}, {self.f_max_n}")


_CONSTRAINTS: dict[tuple[int, float, float, float], tuple[np.ndarray, np.ndarray]] = {}


def _constraints(n: int, mu: float, f_min: float, f_max: float) -> tuple[np.ndarray, np.ndarray]:
    """quadprog's (C, b) with C^T f >= b: 6 rows per stance foot (cached; quadprog leaves them unchanged)."""
    key = (n, mu, f_min, f_max)
    if key not in _CONSTRAINTS:
        C = np.zeros((3 * n, 6 * n))
        b = np.zeros(6 * n)
        for k in range(n):
            x, y, z, col = 3 * k, 3 * k + 1, 3 * k + 2, 6 * k
            C[z, col], b[col] = 1.0, f_min  # f_z >= f_min
            C[z, col + 1], b[col + 1] = -1.0, -f_max  # f_z <= f_max
            C[x, col + 2], C[z, col + 2] = -1.0, mu  # mu f_z - f_x >= 0
            C[x, col + 3], C[z, col + 3] = 1.0, mu  # mu f_z + f_x >= 0
            C[y, col + 4], C[z, col + 4] = -1.0, mu
            C[y, col + 5], C[z, col + 5] = 1.0, mu
        _CONSTRAINTS[key] = (C, b)
    return _CONSTRAINTS[key]


_FORCE_ROWS: dict[int, tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]] = {}


def _force_rows(n: int) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """A fresh (6, 3n) matrix holding the force rows [I I ...] (moment rows zero), and G's diagonal index."""
    if n not in _FORCE_ROWS:
        A = np.zeros((6, 3 * n))
        A[0:3] = np.tile(np.eye(3), n)
        _FORCE_ROWS[n] = (A, np.diag_indices(3 * n))
    A, diag = _FORCE_ROWS[n]
    return A.copy(), diag


def solve_stance_forces(
    config: StanceQPConfig, stance: np.ndarray, r_feet: np.ndarray, wrench_des: np.ndarray
) -> np.ndarray:
    """(4, 3) ground forces on the feet (world, N); zero rows for swing legs.

    stance: (4,) bool; r_feet: (4, 3) foot positions relative to the centre of mass,
    world, m; wrench_des: (6,) desired net force (N) and moment about the COM (N m).
    Falls back to an even vertical split when the QP is infeasible.
    """
    legs = np.flatnonzero(stance)
    out = np.zeros((4, 3))
    n = len(legs)
    if n == 0:
        return out
    r = r_feet[legs]
    A, diag = _force_rows(n)
    # rows of the moment r x f: skew(r) blocks
    A[3, 1::3], A[3, 2::3] = -r[:, 2], r[:, 1]
    A[4, 0::3], A[4, 2::3] = r[:, 2], -r[:, 0]
    A[5, 0::3], A[5, 1::3] = -r[:, 1], r[:, 0]
    AS = A.T * np.asarray(config.weights)
    G = AS @ A
    G[diag] += config.regularisation
    a = AS @ wrench_des
    C, b = _constraints(n, config.friction, config.f_min_n, config.f_max_n)
    try:
        f = quadprog.solve_qp(G, a, C, b, 0)[0]
    except ValueError:
        f = np.zeros(3 * n)
        f[2::3] = max(wrench_des[2], 0.0) / n
    out[legs] = f.reshape(n, 3)
    return out
