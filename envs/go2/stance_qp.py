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


class _Rows:
    """Per stance count n: the (6, 3n) template [I I ...; 0] of A, and where r goes into it.

    The moment rows r x f are the skew(r) blocks; ``flat`` holds their positions in A
    (row-major), ``gather`` which entry of the stance feet's r (n, 3, row-major) each one
    takes and ``sign`` its sign, so that one ``put`` fills them.
    """

    def __init__(self, n: int) -> None:
        self.template = np.zeros((6, 3 * n))
        self.template[0:3] = np.tile(np.eye(3), n)
        self.diag_step = 3 * n + 1  # G.ravel()[::diag_step] is G's diagonal
        flat, gather, sign = [], [], []
        width = 3 * n
        for k in range(n):
            x, y, z = 3 * k, 3 * k + 1, 3 * k + 2
            # (row, column in A, component of r_k, sign): [r]_x f = r x f
            for row, col, comp, sg in (
                (3, y, 2, -1.0),
                (3, z, 1, 1.0),
                (4, x, 2, 1.0),
                (4, z, 0, -1.0),
                (5, x, 1, -1.0),
                (5, y, 0, 1.0),
            ):
                flat.append(row * width + col)
                gather.append(3 * k + comp)
                sign.append(sg)
        self.flat = np.array(flat)
        self.gather = np.array(gather)
        self.sign = np.array(sign)

    def matrix(self, r: np.ndarray) -> np.ndarray:
        """A fresh A for the stance feet's r (n, 3): exact copies (and negations) of r's entries."""
        A = self.template.copy()
        A.put(self.flat, r.take(self.gather) * self.sign)
        return A


_ROWS: dict[int, _Rows] = {}
_WEIGHTS: dict[tuple[float, ...], np.ndarray] = {}


def solve_stance_forces(
    config: StanceQPConfig, stance: np.ndarray, r_feet: np.ndarray, wrench_des: np.ndarray
) -> np.ndarray:
    """(4, 3) ground forces on the feet (world, N); zero rows for swing legs.

    stance: (4,) bool (an array or a list); r_feet: (4, 3) foot positions relative to the centre of mass,
    world, m; wrench_des: (6,) desired net force (N) and moment about the COM (N m).
    Falls back to an even vertical split when the QP is infeasible.
    """
    # a list of flags (the control tick's) is indexed without building an array
    legs = [i for i, x in enumerate(stance) if x] if isinstance(stance, list) else np.flatnonzero(stance)
    n = len(legs)
    if n == 0:
        return np.zeros((4, 3))
    rows = _ROWS.get(n)
    if rows is None:
        rows = _ROWS[n] = _Rows(n)
    A = rows.matrix(r_feet[legs])
    weights = _WEIGHTS.get(config.weights)
    if weights is None:
        weights = _WEIGHTS[config.weights] = np.asarray(config.weights, dtype=float)
    AS = A.T * weights
    G = AS @ A
    G.ravel()[:: rows.diag_step] += config.regularisation  # a view: G is a fresh C-ordered product
    a = AS @ wrench_des
    return forces_from_normal_equations(config, legs, G, a, wrench_des[2])


def forces_from_normal_equations(
    config: StanceQPConfig, legs, G: np.ndarray, a: np.ndarray, fz_des: float
) -> np.ndarray:
    """(4, 3) stance forces (world, N) of the QP ``min 1/2 f^T G f - a^T f`` under the friction
    pyramids and normal-force bounds of the stance feet ``legs`` (indices, in order); zero rows
    for the others. An infeasible QP gives an even vertical split of ``max(fz_des, 0)``."""
    n = len(legs)
    C, b = _constraints(n, config.friction, config.f_min_n, config.f_max_n)
    try:
        f = quadprog.solve_qp(G, a, C, b, 0)[0]
    except ValueError:
        f = np.zeros(3 * n)
        f[2::3] = max(fz_des, 0.0) / n
    out = np.zeros((4, 3))
    for k, leg in enumerate(legs):  # out[legs] = f.reshape(n, 3), without fancy indexing's cost
        out[leg] = f[3 * k : 3 * k + 3]
    return out
