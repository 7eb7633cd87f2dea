"""PyBullet physics client helper: DIRECT mode, fixed time step, solver settings.

One function per job: :func:`connect` opens a configured client, :func:`add_flat_ground`
adds a plane of a given friction (tests and the ``--friction`` walks).
"""

from __future__ import annotations

from dataclasses import dataclass

import pybullet as p


@dataclass(frozen=True)
class SimConfig:
    """Physics settings.

    time_step_s: physics step, s (1 ms or 2 ms); solver_iterations: constraint solver
    iterations per step; gravity_m_s2: magnitude of gravity along -z (world).
    """

    time_step_s: float = 0.002
    solver_iterations: int = 30
    gravity_m_s2: float = 9.81

    def __post_init__(self) -> None:
        if not 0.0005 <= self.time_step_s <= 0.005:
            raise ValueError(f"time_step_s must be in [0.0005, 0.005] s, got {self.time_step_s}")
        if self.solver_iterations < 1:
            raise ValueError(f"solver_iterations must be >= 1, got {self.solver_iterations}")


def connect(config: SimConfig = SimConfig()) -> int:
    """Open a DIRECT PyBullet client configured by ``config``; returns its client id."""
    cid = p.connect(p.DIRECT)
    if cid < 0:
        raise RuntimeError("could not open a PyBullet DIRECT client")
    configure(cid, config)
    return cid


def configure(client_id: int, config: SimConfig = SimConfig()) -> None:
    """Apply ``config`` to an existing client (time step, solver, gravity, cone friction).

    Cone friction (PyBullet's default) keeps friction isotropic. The pyramid approximation
    (``enableConeFriction=0``, used by some public controllers) bounds the two lateral
    friction directions separately, so a foot sliding diagonally to them meets up to
    sqrt(2) times the surface's friction: slip on a patch would depend on the heading.
    """
    p.setGravity(0.0, 0.0, -config.gravity_m_s2, physicsClientId=client_id)
    p.setPhysicsEngineParameter(
        fixedTimeStep=config.time_step_s,
        numSolverIterations=config.solver_iterations,
        enableConeFriction=1,
        physicsClientId=client_id,
    )


def add_flat_ground(client_id: int, friction: float, half_extent_m: float = 50.0) -> int:
    """Add a static flat box whose top face is z = 0, with lateral friction ``friction``.

    Returns the body id. The robot's feet have friction 1.0, so ``friction`` is the
    contact's friction.
    """
    if friction <= 0:
        raise ValueError(f"friction must be > 0, got {friction}")
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[half_extent_m, half_extent_m, 0.5], physicsClientId=client_id)
    body = p.createMultiBody(
        baseMass=0.0, baseCollisionShapeIndex=col, basePosition=[0.0, 0.0, -0.5], physicsClientId=client_id
    )
    p.changeDynamics(body, -1, lateralFriction=friction, physicsClientId=client_id)
    return body
